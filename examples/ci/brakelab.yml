# GitHub Actions for a Formula Student team's own repository: run the team's brakelab campaign
# on every pull request and every push to main, keep main's results as the baseline, and fail a
# pull request on a failed criterion or a regression against main.
#
# Copy to .github/workflows/brakelab.yml in YOUR repository (brakelab is installed as a pinned
# dependency; your campaigns, vehicle files and tolerances live in your repository). Publishing
# the JUnit check and the PR comment needs write permissions, which pull requests from forks do
# not get: that part is in brakelab-publish.yml, which runs after this workflow with the
# repository's own token.
name: brakelab

on:
  pull_request:
  push:
    branches: [main]

permissions:
  contents: read
  actions: read          # download main's baseline artifact

env:
  BRAKELAB: "brakelab==0.2.0"        # pin the version: a new brakelab may change results
  CAMPAIGN: campaigns/ebs.yaml       # your campaign file; or a bundled one by name, e.g. quick
  OUT: out/campaign
  NUMBA_CACHE_DIR: ${{ github.workspace }}/.numba-cache

jobs:
  campaign:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip

      - name: Install brakelab
        run: python -m pip install "$BRAKELAB"

      # The simulator is compiled by numba on first use (about 15 s); keep the compiled cache.
      - name: Cache the compiled simulator
        uses: actions/cache@v4
        with:
          path: ${{ env.NUMBA_CACHE_DIR }}
          key: numba-${{ runner.os }}-py3.11-${{ env.BRAKELAB }}

      - name: Baseline from main (pull requests only)
        if: github.event_name == 'pull_request'
        uses: dawidd6/action-download-artifact@v6
        with:
          workflow: brakelab.yml
          branch: main
          name: brakelab-baseline
          path: baseline
          if_no_artifact_found: warn

      # Simulate (each run is analysed where it is made), without the report: the report
      # step below writes it once, with the baseline comparison, and appends the summary to
      # $GITHUB_STEP_SUMMARY once. Exit 1: a run or a criterion failed.
      - name: Run the campaign
        id: run
        run: brakelab run "$CAMPAIGN" --out "$OUT" --jobs 2 --quiet --no-report
        continue-on-error: true

      # Exit 1 on a failed, marginal or unavailable criterion, or on a regression against
      # main; 2 if the baseline belongs to another campaign.
      - name: Report
        id: report
        if: always()
        run: |
          if [ -f baseline/results.json ]; then
            brakelab report "$OUT" --baseline baseline/results.json --ci
          else
            brakelab report "$OUT" --ci
          fi
        continue-on-error: true

      - name: Upload the report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: brakelab-report
          path: ${{ env.OUT }}/report/

      # main's results are the baseline even when a criterion fails there (a campaign that is
      # expected to fail still needs something to compare with).
      - name: Keep the baseline (main only)
        if: always() && github.event_name == 'push' && hashFiles(format('{0}/report/results.json', env.OUT)) != ''
        uses: actions/upload-artifact@v4
        with:
          name: brakelab-baseline
          path: ${{ env.OUT }}/report/results.json
          overwrite: true

      # For brakelab-publish.yml: which pull request this was.
      - name: Keep the pull request number
        if: always() && github.event_name == 'pull_request'
        run: echo "${{ github.event.number }}" > "$OUT/report/pr-number.txt"

      - name: Fail on a failed criterion or a regression
        if: steps.run.outcome == 'failure' || steps.report.outcome == 'failure'
        run: exit 1
