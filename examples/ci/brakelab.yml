# GitHub Actions: run a brakelab campaign on every pull request, attach the report, publish the
# JUnit results and fail the check on a failed criterion or a regression against main.
#
# Copy to .github/workflows/brakelab.yml. The baseline is the report of the same campaign on
# the main branch, kept as an artifact by the push job below.
name: brakelab

on:
  pull_request:
  push:
    branches: [main]

permissions:
  contents: read
  checks: write          # publish the JUnit results as a check
  pull-requests: write   # comment the Markdown summary on the PR
  actions: read          # download the baseline artifact of main

env:
  CAMPAIGN: campaigns/quick.yaml
  OUT: out/campaign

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
        run: pip install -e .

      - name: Baseline from main (pull requests only)
        if: github.event_name == 'pull_request'
        uses: dawidd6/action-download-artifact@v6
        with:
          workflow: brakelab.yml
          branch: main
          name: brakelab-baseline
          path: baseline
          if_no_artifact_found: warn

      # `brakelab run` simulates every run and writes the report (DIR/report/) at the end.
      # CI=true (set by GitHub) keeps the output plain and appends the summary to
      # $GITHUB_STEP_SUMMARY. Exit 1: a run or a criterion failed.
      - name: Run the campaign
        id: run
        run: brakelab run "$CAMPAIGN" --out "$OUT" --jobs 2 --quiet
        continue-on-error: true

      # Compare with main's results: exit 1 on a regression, 2 if the baseline is of
      # another campaign. Without a baseline this only rewrites the same report.
      - name: Compare with the baseline
        id: compare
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

      - name: Keep the baseline (main only)
        if: github.event_name == 'push' && steps.run.outcome == 'success'
        uses: actions/upload-artifact@v4
        with:
          name: brakelab-baseline
          path: ${{ env.OUT }}/report/results.json

      - name: Publish the JUnit results
        if: always()
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: ${{ env.OUT }}/report/junit.xml
          check_name: brakelab criteria
          detailed_summary: true

      - name: Comment the summary on the pull request
        if: always() && github.event_name == 'pull_request'
        uses: marocchino/sticky-pull-request-comment@v2
        with:
          header: brakelab
          path: ${{ env.OUT }}/report/summary.md

      - name: Fail on a failed criterion or a regression
        if: steps.run.outcome == 'failure' || steps.compare.outcome == 'failure'
        run: exit 1
