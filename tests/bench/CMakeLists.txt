# Checks of the Python benchmark tools (bench/*.py), run with Debian's interpreter: /usr/bin/python3
# with python3-numpy and python3-opencv (scripts/install_deps.sh).
# test_realism_check.py runs bench/realism_check.py on hand-made 12-frame EuRoC folders of known
# noise and motion, and on missing/broken ones (a few seconds; no simulator needed).
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_realism_check
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/test_realism_check.py)
  set_tests_properties(bench_realism_check PROPERTIES LABELS "bench;realism" TIMEOUT 60)
endif()
# test_suite_html.py: the bench suite's HTML page (bench/suite_html.py, run_suite.py --html) from
# hand-made summaries and result files (a second); with --chromium the page in headless Chromium
# (skipped, exit 77, when Chromium is absent).
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_suite_html COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/test_suite_html.py)
  set_tests_properties(bench_suite_html PROPERTIES LABELS "bench;report" TIMEOUT 60)
  add_test(NAME bench_suite_html_chromium
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/test_suite_html.py --chromium)
  set_tests_properties(bench_suite_html_chromium PROPERTIES LABELS "bench;report" TIMEOUT 240 SKIP_RETURN_CODE 77)
endif()
# test_tile_laps.py: bench/loop/tile_laps.py (the 30-minute looping sequence of the long-run
# benchmark) on a hand-made 1.2 s folder: length, timestamps, hard links, repeated IMU and
# ground truth, and the refusals (a motion that does not repeat, a source shorter than a lap).
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_tile_laps COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/loop/test_tile_laps.py)
  set_tests_properties(bench_tile_laps PROPERTIES LABELS "bench;loop" TIMEOUT 60)
endif()
# test_update_benchmarks.py: bench/update_benchmarks.py (make bench-tables: docs/benchmarks.md's
# generated tables refreshed from the bench scripts' table.md files) on hand-made documents:
# replacement, kept blocks, --check, and malformed markers named by file and line.
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_update_benchmarks COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/test_update_benchmarks.py)
  set_tests_properties(bench_update_benchmarks PROPERTIES LABELS "bench;docs" TIMEOUT 60)
endif()
# test_track_accuracy.py: bench/track_accuracy.py (KLT tracks against the simulator's depth ground
# truth, issue 21) on a hand-made plane sliding 2 px per frame: small errors with the true poses,
# the predicted growth with 20 % wrong ones, and missing depth / an unreadable image named.
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_track_accuracy COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/test_track_accuracy.py)
  set_tests_properties(bench_track_accuracy PROPERTIES LABELS "bench;frontend" TIMEOUT 60)
endif()
# test_run_difficult.py: bench/run_difficult.py (make bench-difficult, issue 21) on a one-sequence
# 4 s suite at half resolution it generates: the cell's row, results and plot, a failing run
# named, a missing binary and a bad mode refused (~10 s).
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_run_difficult
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/test_run_difficult.py $<TARGET_FILE:supervins>)
  set_tests_properties(bench_run_difficult PROPERTIES LABELS "bench;estimator" TIMEOUT 120)
endif()
