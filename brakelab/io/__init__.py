"""All file I/O of brakelab: vehicle files, campaign files, MCAP logs, manifests, reports."""
