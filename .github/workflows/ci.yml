# CI on GitHub Actions: the project's own checks (.ci/run: fmt, clippy, the tests, the
# downstream example, packaging), and the ablation matrices at smoke size, one job per cell of
# every configs/matrix/*.toml (one seed, 2000 frames), each uploading its run folder, then one
# job that writes each matrix's report from them. A test (tests/tests/ci_workflow.rs) keeps
# the cells listed here equal to the matrix files'; `cargo xtask matrix <file> --emit github`
# prints a matrix file's entries.
name: ci

on:
  push:
  pull_request:

jobs:
  checks:
    runs-on: ubuntu-latest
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
    runs-on: ubuntu-latest
    timeout-minutes: 45
    strategy:
      fail-fast: false
      matrix:
        include:
          - { matrix: crafting-kmeans, cell: 4-steps+attention }
          - { matrix: crafting-kmeans, cell: 4-steps+kmeans-dijkstra }
          - { matrix: crafting-kmeans, cell: 4-steps+kmeans-greedy }
          - { matrix: generative-vs-discriminative, cell: 1k+discriminative }
          - { matrix: generative-vs-discriminative, cell: 1k+generative }
          - { matrix: generative-vs-discriminative, cell: 2k+discriminative }
          - { matrix: generative-vs-discriminative, cell: 2k+generative }
          - { matrix: generative-vs-discriminative, cell: 5k+discriminative }
          - { matrix: generative-vs-discriminative, cell: 5k+generative }
          - { matrix: generative-vs-discriminative, cell: 10k+discriminative }
          - { matrix: generative-vs-discriminative, cell: 10k+generative }
          - { matrix: generative-vs-discriminative, cell: 20k+discriminative }
          - { matrix: generative-vs-discriminative, cell: 20k+generative }
          - { matrix: generative-vs-discriminative, cell: 50k+discriminative }
          - { matrix: generative-vs-discriminative, cell: 50k+generative }
          - { matrix: learned-map-data, cell: freeze-horn+hand-crafted }
          - { matrix: learned-map-data, cell: freeze-horn+data-10 }
          - { matrix: learned-map-data, cell: freeze-horn+data-25 }
          - { matrix: learned-map-data, cell: freeze-horn+data-50 }
          - { matrix: learned-map-data, cell: freeze-horn+data-100 }
          - { matrix: paper-ablations, cell: freeze-wand+attention }
          - { matrix: paper-ablations, cell: freeze-wand+count }
          - { matrix: paper-ablations, cell: freeze-wand+random-explore }
          - { matrix: paper-ablations, cell: freeze-wand+random-embedding }
          - { matrix: paper-ablations, cell: freeze-wand+kmeans-dijkstra }
          - { matrix: paper-ablations, cell: freeze-wand+kmeans-greedy }
          - { matrix: paper-ablations, cell: freeze-wand+attention-no-memory }
          - { matrix: paper-ablations, cell: freeze-wand+kmeans-dijkstra-no-memory }
          - { matrix: paper-ablations, cell: freeze-wand+generative }
          - { matrix: paper-ablations, cell: levitate-potion+attention }
          - { matrix: paper-ablations, cell: levitate-potion+count }
          - { matrix: paper-ablations, cell: levitate-potion+random-explore }
          - { matrix: paper-ablations, cell: levitate-potion+random-embedding }
          - { matrix: paper-ablations, cell: levitate-potion+kmeans-dijkstra }
          - { matrix: paper-ablations, cell: levitate-potion+kmeans-greedy }
          - { matrix: paper-ablations, cell: levitate-potion+attention-no-memory }
          - { matrix: paper-ablations, cell: levitate-potion+kmeans-dijkstra-no-memory }
          - { matrix: paper-ablations, cell: levitate-potion+generative }
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@1.95.0
      - uses: Swatinem/rust-cache@v2
      - name: The cell at smoke size
        run: cargo xtask matrix "configs/matrix/${{ matrix.matrix }}.toml" --smoke --cell "${{ matrix.cell }}" --out runs
      - uses: actions/upload-artifact@v4
        with:
          name: cell-${{ matrix.matrix }}-${{ matrix.cell }}
          path: runs/

  report:
    needs: ablations
    if: always()
    runs-on: ubuntu-latest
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
      - name: The matrix reports
        run: |
          for matrix in configs/matrix/*.toml; do
            cargo xtask matrix "$matrix" --smoke --out runs --report
          done
      - uses: actions/upload-artifact@v4
        with:
          name: reports
          path: |
            runs/*/report.md
            runs/*/*.svg
