# Runs after the brakelab workflow, in the context of the base repository: it may write checks
# and comments even when the pull request came from a fork (the campaign itself ran with a
# read-only token and only uploaded its report). It runs no code from the pull request.
name: brakelab publish

on:
  workflow_run:
    workflows: [brakelab]
    types: [completed]

permissions:
  actions: read
  checks: write
  pull-requests: write

jobs:
  publish:
    if: github.event.workflow_run.event == 'pull_request'
    runs-on: ubuntu-latest
    steps:
      - uses: actions/download-artifact@v4
        with:
          name: brakelab-report
          path: report
          run-id: ${{ github.event.workflow_run.id }}
          github-token: ${{ secrets.GITHUB_TOKEN }}

      - name: Pull request number
        id: pr
        run: echo "number=$(cat report/pr-number.txt)" >> "$GITHUB_OUTPUT"

      - name: Publish the JUnit results
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: report/junit.xml
          check_name: brakelab criteria
          commit: ${{ github.event.workflow_run.head_sha }}
          detailed_summary: true

      - name: Comment the summary on the pull request
        uses: marocchino/sticky-pull-request-comment@v2
        with:
          header: brakelab
          number: ${{ steps.pr.outputs.number }}
          path: report/summary.md
