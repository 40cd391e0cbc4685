"""Campaign reports: HTML, Markdown, JSON, CSV and JUnit from a campaign's logs, with baseline
comparison (entry point :func:`brakelab.report.build.write_report`)."""
