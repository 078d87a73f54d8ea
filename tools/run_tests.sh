#!/usr/bin/env bash
# Run every test: linters, Python unit tests (pytest), and all rostests/gtests through
# `catkin_make run_tests`; results are read back from JUnit XML with catkin_test_results.
# Ends with one line "N passed, N failed" and exits non-zero when anything failed.
set -o pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
# shellcheck disable=SC1091
source setup/env.sh
RESULTS="$ROOT/build/test_results"
rm -rf "$RESULTS"
mkdir -p "$RESULTS/lint" "$RESULTS/python"
step() { printf '\n==== %s ====\n' "$*"; }

step "catkin_lint"
catkin_lint -W2 --strict --quiet src > "$RESULTS/lint/catkin_lint.txt" 2>&1
python3 tools/junit.py lint catkin_lint $? "$RESULTS/lint/catkin_lint.txt" "$RESULTS/lint/catkin_lint.xml"

step "flake8 (Python)"
mapfile -t PYFILES < <(tools/python_files.sh)
python3 -m flake8 --config setup/flake8.cfg "${PYFILES[@]}" > "$RESULTS/lint/flake8.txt" 2>&1
python3 tools/junit.py lint flake8 $? "$RESULTS/lint/flake8.txt" "$RESULTS/lint/flake8.xml"

step "Python unit tests (pytest)"
mapfile -t UNIT < <(ls -d src/*/test/unit 2>/dev/null)
# one BLAS thread, as the sweep workers and the benchmarks run (results then agree to the last bit)
OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 python3 -m pytest -q -p no:cacheprovider --junitxml="$RESULTS/python/pytest.xml" "${UNIT[@]}"

step "catkin_make run_tests (rostest, gtest; one at a time: they share displays, ports and 2 cores)"
catkin_make run_tests -j"${AGSIM_TEST_JOBS:-1}" > "$RESULTS/run_tests.log" 2>&1
grep -E "^(\[ROSTEST\]|\[ROSUNIT\]|SUMMARY|\s*\* RESULT|\[ *(OK|FAILED|PASSED) *\])" "$RESULTS/run_tests.log" | tail -60 || true

step "results"
catkin_test_results --all "$RESULTS" | tail -40
python3 tools/junit.py summary "$RESULTS"
