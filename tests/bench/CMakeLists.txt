# Checks of the Python benchmark tools (bench/*.py), run with Debian's interpreter: /usr/bin/python3
# with python3-numpy and python3-opencv (scripts/install_deps.sh).
# test_realism_check.py runs bench/realism_check.py on hand-made 12-frame EuRoC folders of known
# noise and motion, and on missing/broken ones (a few seconds; no simulator needed).
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_realism_check
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/test_realism_check.py)
  set_tests_properties(bench_realism_check PROPERTIES LABELS "bench;realism" TIMEOUT 60)
endif()
