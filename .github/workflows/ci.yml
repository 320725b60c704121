# CI on GitHub Actions: the project's own checks (.ci/run: fmt, clippy, the tests, the
# downstream example, packaging), and the ablation matrix at smoke size, one job per cell of
# configs/matrix/paper-ablations.toml (one seed, 2000 frames), each uploading its run folder,
# then one job that writes the matrix report from them. A test (tests/tests/ci_workflow.rs)
# keeps the cells listed here equal to the matrix file's.
name: ci

on:
  push:
  pull_request:

jobs:
  checks:
    runs-on: ubuntu-24.04
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@1.95.0
        with:
          components: rustfmt, clippy
      # The Python the real MiniHack's pinned packages were measured with.
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - run: .ci/run

  ablations:
    runs-on: ubuntu-24.04
    timeout-minutes: 45
    strategy:
      fail-fast: false
      matrix:
        cell:
          - freeze-wand+attention
          - freeze-wand+count
          - freeze-wand+random-explore
          - freeze-wand+random-embedding
          - levitate-potion+attention
          - levitate-potion+count
          - levitate-potion+random-explore
          - levitate-potion+random-embedding
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@1.95.0
      - uses: Swatinem/rust-cache@v2
      - name: The cell at smoke size
        run: cargo xtask matrix configs/matrix/paper-ablations.toml --smoke --cell "${{ matrix.cell }}" --out runs
      - uses: actions/upload-artifact@v4
        with:
          name: cell-${{ matrix.cell }}
          path: runs/

  report:
    needs: ablations
    if: always()
    runs-on: ubuntu-24.04
    timeout-minutes: 45
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@1.95.0
      - uses: Swatinem/rust-cache@v2
      - uses: actions/download-artifact@v4
        with:
          pattern: cell-*
          path: runs/
          merge-multiple: true
      - name: The matrix report
        run: cargo xtask matrix configs/matrix/paper-ablations.toml --smoke --out runs --report
      - uses: actions/upload-artifact@v4
        with:
          name: report
          path: |
            runs/paper-ablations/report.md
            runs/paper-ablations/*.svg
