#!/usr/bin/env bash
# Checking builds of the test suite (CI runs both):
#   ./scripts/sanitize.sh asan   AddressSanitizer + UndefinedBehaviorSanitizer: the C++ tests and
#                                the command-line tests against an instrumented tofsim
#   ./scripts/sanitize.sh tsan   ThreadSanitizer: the threaded tests (background writers, the
#                                viewer's simulation worker, signals during a render)
# Builds go to build-check/ (shared with scripts/fuzz-smoke.sh) and build-tsan/, with clang at
# -O1 and line tables only: a checking build of the whole library at -O2 -g took about four
# times as long on two cores. They are kept, so a second run rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:?usage: sanitize.sh asan|tsan}
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
supp="$PWD/tests/sanitizers"

configure() {  # DIR CMAKE-OPTIONS...
  local dir=$1
  shift
  [[ -f $dir/CMakeCache.txt ]] || CC=clang CXX=clang++ cmake -S . -B "$dir" "${generator[@]}" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DTOF_BUILD_BENCH=OFF \
    -DPython_EXECUTABLE=/usr/bin/python3 "$@"
}

case $kind in
  asan)
    # The fuzz targets' build: ASan and UBSan everywhere (fuzz-smoke.sh builds the rest in it).
    configure build-check -DTOF_FUZZ=ON
    cmake --build build-check --parallel "$(nproc)" --target tof_tests tofsim tofsim_example_stage
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
    export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
    export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
    # The Python module and the viewer run inside uninstrumented programs (python3, Mesa):
    # they are covered by the plain build.
    ctest --test-dir build-check --output-on-failure --timeout 900 -j "$(nproc)" \
      -E 'python_module|viewer_screenshots|stages_doc_in_sync|install_and_out_of_tree_plugin|multipath_suite_small'
    ;;
  tsan)
    configure build-tsan -DTOF_SANITIZE=thread
    cmake --build build-tsan --parallel "$(nproc)" --target tof_tests tofsim
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
    ./build-tsan/tests/tof_tests --gtest_filter='BackgroundWriter.*:SimulationWorker.*:ImportIsolation.AStopRequest*'
    # Renders with one TBB thread (ThreadSanitizer cannot see TBB's own synchronisation, which
    # would flood it with false reports); the background writers, progress and signal handling
    # keep their threads.
    wrapper=build-tsan/tofsim-one-tbb-thread
    printf '#!/usr/bin/env bash\nif [[ $1 == render ]]; then exec "%s" render --threads 1 "${@:2}"; fi\nexec "%s" "$@"\n' \
      "$PWD/build-tsan/tofsim" "$PWD/build-tsan/tofsim" > "$wrapper"
    chmod +x "$wrapper"
    /usr/bin/python3 tests/cli_test.py "$wrapper" . CommandLine.test_a_signal_stops_cleanly_and_resume_completes \
      CommandLine.test_progress_on_a_pipe_and_quiet CommandLine.test_every_format_reads_back_with_independent_readers
    /usr/bin/python3 tests/integrity_test.py "$wrapper" . \
      Integrity.test_a_second_render_into_a_busy_folder_exits_2_at_once \
      Integrity.test_a_hanging_importer_is_stopped_by_its_time_limit_and_by_signals
    ;;
  *) echo "usage: sanitize.sh asan|tsan" >&2; exit 2 ;;
esac
