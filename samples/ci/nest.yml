# Nest the jobs in samples/ci/ on every push that changes parts or jobs.
# Copy this file to .github/workflows/nest.yml; the batch step fails the
# workflow when a job leaves a part unplaced (exit 1) or a job is invalid
# (exit 2), and the layouts are uploaded either way.
name: nest

on:
  push:
    paths: ["samples/**"]
  pull_request:
    paths: ["samples/**"]
  workflow_dispatch:

jobs:
  nest:
    runs-on: ubuntu-latest
    timeout-minutes: 20
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install polyplace
        run: pip install .
      - name: Nest every job
        run: polyplace batch samples/ci/*.toml --out nest-out --json > nest-out.json
      - name: Check every layout
        run: for f in nest-out/*/layout.json; do polyplace check "$f"; done
      - name: Summary
        if: always()
        run: |
          python - <<'PY' >> "$GITHUB_STEP_SUMMARY"
          import json, pathlib
          p = pathlib.Path("nest-out/batch.json")
          if not p.exists():
              print("no batch.json: the batch did not run")
              raise SystemExit
          print("| job | status | sheets | utilization | unplaced | evaluations | seconds |")
          print("|---|---|---|---|---|---|---|")
          for j in json.loads(p.read_text())["jobs"]:
              print(f"| {j['name']} | {j['status']} | {j['sheets']} | {100 * j['utilization']:.1f} % "
                    f"| {j['unplaced']} | {j['evaluations']} | {j['seconds']} |")
          PY
      - name: Upload the layouts
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: layouts
          path: nest-out/
          if-no-files-found: warn
