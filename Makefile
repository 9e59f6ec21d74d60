# Thin wrappers around CMake. `make demo` and `make test` install what is missing, configure,
# build in Release and run; everything else is reachable through the `supervins` command.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: deps configure build test demo clean format train-models bench-nn

deps:
	./scripts/install_deps.sh

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS) --timeout 1800

demo: build
	./scripts/demo.sh $(BUILD)

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD)

# The project's own SuperPoint + LightGlue weights from nothing (models/, see models/MODEL_CARD.md).
# CPU by default; DEVICE=cuda for a GPU. Resumable: run it again after an interruption.
train-models: deps
	./training/train_models.sh

# Neural inference benchmarks (docs/benchmarks.md, "Neural inference").
bench-nn: configure
	cmake --build $(BUILD) --target bench_nn -j$(JOBS)
	./$(BUILD)/bin/bench_nn --benchmark_min_time=1 --benchmark_repetitions=3

# Loop-closure benchmarks (docs/benchmarks.md, "Loop closure").
.PHONY: bench-loop
bench-loop: configure
	cmake --build $(BUILD) --target bench_loop -j$(JOBS)
	./$(BUILD)/bin/bench_loop

# Loop recall against ground truth (issue 20; docs/benchmarks.md, "Loop recall (issue 20)"):
# simulated flights on EuRoC motions with many revisits (generated with their depth into
# $(BUILD)/loop-recall-sequences/ when missing: ~35 min per 90 s flight on one core), mono and
# stereo, KLT; recall of the ground-truth revisit places at 100 % precision, the PR curve of the
# candidate scores (PNG), accepted loops' pose errors, keyframes skipped, ATE VIO vs loop-corrected.
# LOOP_RECALL_SET=full adds V1_01 dark, V1_02 normal/blur, V2_01 normal/dark and MH_01 normal
# (80-120 s each); LOOP_RECALL_ARGS passes more options (e.g. "--runs 3 --modes mono").
LOOP_RECALL_SET ?= small
.PHONY: bench-loop-recall
bench-loop-recall: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	/usr/bin/python3 bench/loop_recall.py --supervins $(BUILD)/bin/supervins --set $(LOOP_RECALL_SET) --generate \
	    --sequences $(BUILD)/loop-recall-sequences --out $(BUILD)/bench-loop-recall \
	    --markdown $(BUILD)/bench-loop-recall/table.md --json $(BUILD)/bench-loop-recall/results.json \
	    --png $(BUILD)/bench-loop-recall/pr_curves.png $(LOOP_RECALL_ARGS)

# Difficult motion (issue 21; docs/benchmarks.md, "Difficult motion"): bench/suites/sim_difficult.yaml
# (MH_04's path, dark and normal; generated into $(BUILD)/sim-difficult when missing, ~10 min),
# KLT mono and stereo, one deterministic run per cell, scored by bench/drift_analysis.py; the
# table goes to $(BUILD)/bench-difficult/table.md, the drift and bias plots to docs/images.
.PHONY: bench-difficult
bench-difficult: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	/usr/bin/python3 bench/run_difficult.py --supervins $(BUILD)/bin/supervins --sequences $(BUILD)/sim-difficult \
	    --out $(BUILD)/bench-difficult --markdown $(BUILD)/bench-difficult/table.md --images docs/images

# Bounded memory over a long run (issue 17, item 7; docs/benchmarks.md, "A 30-minute looping
# run"): one simulated 20.5 s lap of a circle (loop_trajectories.py lap, ~5 CPU-min to render)
# tiled into 30 minutes (tile_laps.py: images hard-linked), then a mono KLT run with loop
# closure watched from outside: RSS, CPU time per frame and loops per sequence minute
# (samples.csv, minutes.csv, summary.json, long_run.png in $(LONG_RUN_OUT)/run). About an hour
# on 2 cores. LONG_RUN_ARGS passes more options to long_run.py (e.g. "-- --loop-descriptors float").
LONG_RUN_OUT ?= $(BUILD)/bench-long-run
LONG_RUN_ARGS ?=
.PHONY: bench-long-run
bench-long-run: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	mkdir -p $(LONG_RUN_OUT)
	test -d $(LONG_RUN_OUT)/lap_sim/mav0 || ( /usr/bin/python3 bench/loop/loop_trajectories.py lap $(LONG_RUN_OUT)/lap.tum 23 && \
	    ./$(BUILD)/bin/supervins sim --preset normal --seed 12 --trajectory $(LONG_RUN_OUT)/lap.tum --duration 21 \
	    --out $(LONG_RUN_OUT)/lap_sim )
	test -d $(LONG_RUN_OUT)/loop30/mav0 || /usr/bin/python3 bench/loop/tile_laps.py --source $(LONG_RUN_OUT)/lap_sim \
	    --period 20.5 --duration 1800 --out $(LONG_RUN_OUT)/loop30
	/usr/bin/python3 bench/loop/long_run.py --supervins $(BUILD)/bin/supervins --dataset $(LONG_RUN_OUT)/loop30 \
	    --config config/sim_mono_imu.yaml --mode mono --out $(LONG_RUN_OUT)/run $(LONG_RUN_ARGS)

# The shipped loop-closure vocabulary, models/vocabulary_superpoint_supervins.bin, from the
# shipped SuperPoint weights (scripts/train_vocabulary.sh; docs/benchmarks.md, "Loop closure").
.PHONY: vocabulary
vocabulary: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	SUPERVINS=$(BUILD)/bin/supervins scripts/train_vocabulary.sh

# The simulated benchmark suite (bench/suites/sim.yaml, docs/simulator.md) into
# $(BUILD)/sim-suite/<name>/; sequences already generated with the same configuration are
# skipped. SIM_ARGS passes options, e.g. SIM_ARGS="--only V101_dark --duration 10".
# SUITE=hard picks the hard suite (bench/suites/sim_hard.yaml: lamps, auto-exposure, changing
# light, low texture, night) into $(BUILD)/sim-suite-hard/; bench-suite follows the same choice.
SUITE ?= default
ifeq ($(SUITE),hard)
SUITE_FILE := bench/suites/sim_hard.yaml
SIM_SUITE_OUT ?= $(BUILD)/sim-suite-hard
BENCH_SUITE_OUT ?= $(BUILD)/bench-suite-hard
else ifeq ($(SUITE),default)
SUITE_FILE := bench/suites/sim.yaml
SIM_SUITE_OUT ?= $(BUILD)/sim-suite
BENCH_SUITE_OUT ?= $(BUILD)/bench-suite
else
$(error SUITE must be default or hard, not '$(SUITE)')
endif
SIM_ARGS ?=
.PHONY: sim-suite
sim-suite: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	./$(BUILD)/bin/supervins sim --suite $(SUITE_FILE) --out $(SIM_SUITE_OUT) $(SIM_ARGS)

# End-to-end benchmark of every front end with the estimator (docs/benchmarks.md, "Learned front
# end (end to end)"): the suite above (generated first when missing) plus the real V1_01 clip,
# klt, superpoint, hybrid (and xfeat when ../shared has its weights), mono and stereo, 3 runs.
# Resumable: runs whose result JSON is complete are skipped, and the table is made from every
# result in $(BUILD)/bench-suite, so the suite can be run in chunks; the table goes to table.md and one HTML
# page of the suite (ratios to KLT coloured) to suite.html there. SUITE_ARGS passes options,
# e.g. SUITE_ARGS="--only V101_dark --modes mono", SUITE_ARGS=--rerun (run everything again), SUITE_ARGS=--table-only.
SUITE_ARGS ?=
.PHONY: bench-suite
bench-suite: sim-suite
	/usr/bin/python3 bench/run_suite.py --supervins $(BUILD)/bin/supervins --suite $(SUITE_FILE) \
	    --sequences $(SIM_SUITE_OUT) --out $(BENCH_SUITE_OUT) --markdown $(BENCH_SUITE_OUT)/table.md \
	    --html $(BENCH_SUITE_OUT)/suite.html $(SUITE_ARGS)

# End-to-end benchmark of the classical (KLT) front end with the estimator (docs/benchmarks.md,
# "Classical front end + estimator (end to end)"): every suite sequence above (generated first
# when missing), mono+IMU and stereo+IMU, 3 runs each, plus the real V1_01 clip; fails when an
# issue-4 target on the `normal` sequences is missed. KLT_ARGS passes options, e.g.
# KLT_ARGS="--only V101_normal --runs 1".
KLT_ARGS ?=
.PHONY: bench-klt
bench-klt: sim-suite
	/usr/bin/python3 bench/run_klt_suite.py --supervins $(BUILD)/bin/supervins --sequences $(SIM_SUITE_OUT) \
	    --out $(BUILD)/bench-klt --markdown $(BUILD)/bench-klt/table.md --check $(KLT_ARGS)

# Real MH_05 images as the ruler (issue 15; docs/benchmarks.md, "Real MH_05 images (issue 15)"):
# the frame-pair ruler of every front end at gaps 1-20 on ../shared/data/real/euroc_MH05_clip_10s,
# then the semi-real sequence (those images + a SYNTHETIC IMU from the ground truth, `supervins
# add-imu`) with `run --mono`, 3 runs per front end. Resumable: finished rulers and runs are kept
# in $(BUILD)/bench-real. REAL_ARGS passes options, e.g. REAL_ARGS="--frontends klt --runs 1",
# REAL_ARGS=--rerun, REAL_ARGS=--table-only.
REAL_ARGS ?=
.PHONY: bench-real
bench-real: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	/usr/bin/python3 bench/run_real.py --supervins $(BUILD)/bin/supervins --out $(BUILD)/bench-real \
	    --markdown $(BUILD)/bench-real/table.md $(REAL_ARGS)

# Realism check (docs/simulator.md, "Realism check"; issue 14): the simulator flying the motions
# of the two real clips (bench/suites/realism.yaml, generated into $(REALISM_OUT)/<name>/, skipped
# when the saved configuration matches) against the real images, by bench/realism_check.py:
# tables in $(REALISM_OUT)/{V101,MH05}.md, every number in .json. `realism-run` does the same
# without building, with any binary: make realism-run SUPERVINS=/path/to/supervins.
REALISM_OUT ?= $(BUILD)/realism
REALISM_V101 ?= ../shared/data/real/kimera_micro_euroc_V1_01
REALISM_MH05 ?= ../shared/data/real/euroc_MH05_clip_10s
REALISM_SUITE ?= bench/suites/realism.yaml
REALISM_ARGS ?=
SUPERVINS ?= $(BUILD)/bin/supervins
.PHONY: realism-check realism-run
realism-check: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	$(MAKE) --no-print-directory realism-run BUILD=$(BUILD)

realism-run:
	$(SUPERVINS) sim --suite $(REALISM_SUITE) --out $(REALISM_OUT)
	/usr/bin/python3 bench/realism_check.py --real $(REALISM_V101) \
	    --sim $(REALISM_OUT)/V101_clip_normal --label sim_normal --sim $(REALISM_OUT)/V101_clip_low_texture --label sim_low_texture \
	    --json $(REALISM_OUT)/V101.json --markdown $(REALISM_OUT)/V101.md $(REALISM_ARGS)
	/usr/bin/python3 bench/realism_check.py --real $(REALISM_MH05) \
	    --sim $(REALISM_OUT)/MH05_clip_normal --label sim_normal --sim $(REALISM_OUT)/MH05_clip_dark --label sim_dark \
	    --sim $(REALISM_OUT)/MH05_clip_aec --label sim_aec --sim $(REALISM_OUT)/MH05_clip_shadows --label sim_shadows \
	    --sim $(REALISM_OUT)/MH05_clip_low_texture --label sim_low_texture \
	    --json $(REALISM_OUT)/MH05.json --markdown $(REALISM_OUT)/MH05.md $(REALISM_ARGS)

# Sub-pixel keypoints (issue 15; docs/benchmarks.md, "Sub-pixel keypoints and the features
# tool"): localisation error of the shipped SuperPoint to exact synthetic corners, with and
# without refinement, at 752x480 and at the run resolution; and plain RANSAC against MAGSAC++ on
# real EuRoC frames warped by known homographies. Python reference models, a few minutes each.
.PHONY: bench-corners bench-ransac
bench-corners:
	/usr/bin/python3 training/eval_corner_localisation.py --json $(BUILD)/bench-corners.json
bench-ransac:
	/usr/bin/python3 training/eval_ransac_methods.py --json $(BUILD)/bench-ransac.json

# Fault injection (docs/robustness.md; issue 17): every fault of bench/fault_injection.py
# injected into one simulated 20 s sequence, run in mono and stereo; FAULT_ARGS adds options
# (e.g. --frontends klt,superpoint, --faults NAME,NAME).
.PHONY: bench-faults
FAULT_ARGS ?=
bench-faults: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	/usr/bin/python3 bench/fault_injection.py --supervins $(BUILD)/bin/supervins --out $(BUILD)/bench-faults \
	    --json $(BUILD)/bench-faults/results.json --markdown $(BUILD)/bench-faults/table.md $(FAULT_ARGS)

# The same faults with the learned front end (superpoint, the shipped weights), its own table.
.PHONY: bench-faults-learned
bench-faults-learned: configure
	cmake --build $(BUILD) --target supervins -j$(JOBS)
	/usr/bin/python3 bench/fault_injection.py --supervins $(BUILD)/bin/supervins --out $(BUILD)/bench-faults-learned \
	    --frontends superpoint --json $(BUILD)/bench-faults-learned/results.json \
	    --markdown $(BUILD)/bench-faults-learned/table.md $(FAULT_ARGS)

# docs/benchmarks.md's generated tables (the blocks between `<!-- bench-table: SOURCE -->` and
# `<!-- /bench-table -->`) refreshed from the bench scripts' table.md files under $(BUILD)
# (bench/update_benchmarks.py); blocks whose results this checkout does not have are kept and
# listed. BENCH_TABLES_ARGS=--check only reports stale blocks (exit 1 when one is).
BENCH_TABLES_ARGS ?=
.PHONY: bench-tables
bench-tables:
	/usr/bin/python3 bench/update_benchmarks.py --build $(BUILD) $(BENCH_TABLES_ARGS)

# The whole ctest suite under AddressSanitizer + UndefinedBehaviorSanitizer (issue 17): GCC,
# RelWithDebInfo, in $(SANITIZE_BUILD)/; any undefined behaviour, memory error or leak stops the
# program that met it, and its test fails (docs/benchmarks.md, "Fuzzing and sanitizers").
SANITIZE_BUILD ?= build-sanitize
.PHONY: test-sanitize
test-sanitize: deps
	cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSUPERVINS_SANITIZE=ON $(CMAKE_FLAGS)
	cmake --build $(SANITIZE_BUILD) -j$(JOBS)
	ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	    ctest --test-dir $(SANITIZE_BUILD) --output-on-failure -j$(JOBS) --timeout 3600

# Fuzzing (issue 17): libFuzzer targets for every parser, built with clang-14 + ASan + UBSan in
# build-fuzz/, each run for FUZZ_RUNS executions (or FUZZ_SECONDS); results in
# build-fuzz/fuzz-results/ (docs/benchmarks.md, "Fuzzing and sanitizers").
.PHONY: fuzz
FUZZ_RUNS ?= 1000000
FUZZ_SECONDS ?= 3600
fuzz:
	cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
	    -DSUPERVINS_FUZZ=ON -DSUPERVINS_WERROR=OFF -DSUPERVINS_BUILD_TESTS=OFF -DSUPERVINS_BUILD_BENCH=OFF
	cmake --build build-fuzz -j$(JOBS) --target fuzz_trajectory fuzz_euroc_dataset fuzz_yaml_configs fuzz_binary_files
	/usr/bin/python3 bench/run_fuzz.py --build build-fuzz --out build-fuzz/fuzz-results --runs $(FUZZ_RUNS) \
	    --seconds $(FUZZ_SECONDS) --json build-fuzz/fuzz-results/results.json \
	    --markdown build-fuzz/fuzz-results/table.md
