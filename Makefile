# The two commands of README.md:  make validate  |  make test
# Both install what is missing (scripts/install-deps.sh), configure and build Release.
BUILD  ?= build
JOBS   ?= 2
CMAKE_FLAGS ?=

.PHONY: all deps configure build test test-heavy validate bench gold gold-spread clean test-asan test-race fuzz

all: build

deps:
	bash scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# unit + verification + regression; the long `heavy` studies run from `make validate` / `make test-heavy`.
# ctest runs JOBS tests at once, each on one OpenMP thread: more threads than cores makes OpenMP's
# spin-waiting barriers orders of magnitude slower.
test: build
	cd $(BUILD) && OMP_NUM_THREADS=1 ctest -LE heavy --output-on-failure -j $(JOBS) --timeout 1500

# The slowest heavy study, the three-level Taylor bar on both solvers at the shipped Courant 0.05, takes
# about 100 minutes on 2 cores (the FE run at R/10 alone about an hour): hence the 9000 s per test.
test-heavy: build
	cd $(BUILD) && ctest -L heavy --output-on-failure --timeout 9000

# Sanitizer builds (docs/DEVELOPING.md "Sanitizers, race checker, fuzzing"), each in its own tree.
# test-asan: ASan + UBSan (any report fails the test), deal.II included, the unit and verification
# labels at one thread. test-race: ThreadSanitizer + libomp's Archer (Clang, libomp, no deal.II: it
# links libgomp) at OMP_NUM_THREADS=2 so that every parallel loop runs on two threads, on the unit
# label (every case's solver loops through the CLI smoke runs) plus RACE_TESTS, the verification
# tests that run the parallel loops the unit label does not (updated Lagrangian, hourglass control);
# the whole verification label is `make test-race RACE_LABELS='^(unit|verification)$$' RACE_TESTS=`
# (TSan runs ~10x slower: it would not fit .ci/run's 70 minutes, docs/DEVELOPING.md).
# fuzz: each libFuzzer harness of tests/fuzz for FUZZ_SECONDS on its committed corpus.
ASAN_BUILD ?= build-asan
RACE_BUILD ?= build-race
FUZZ_BUILD ?= build-fuzz
CLANGXX    ?= clang++-14
ARCHER     ?= /usr/lib/llvm-14/lib/libarcher.so
SAN_LABELS ?= ^(unit|verification)$$
# Left out of the ASan+UBSan run for time only (each passes in the Release tree of `make test`): the
# ten longest tests under ASan, 70-560 s each (40-170x their Release time; sessions 7 and 9,
# docs/DEVELOPING.md "Budget"), together more than half of the ASan run's test time. Their code runs
# under ASan all the same:
# - the fluid solver's summation, Tait and wall passes (FluidHydrostatic, FluidPoiseuille) in
#   cli.smoke_hydrostatic_column, cli.smoke_poiseuille, FluidPeriodicBox and the dam-break tests;
# - the rigid wall (RigidWall.ElasticBarBounces) in cli.smoke_taylor_bar and
#   RigidWall.ThreeDimensionalElasticBarKeepsItsMechanicalEnergy;
# - the FE reference's full and mean-dilatation integration (FemLocking) in FemPatch and FemDynamics;
# - hourglass control (StabilityHourglass.AccuracyEffect, StabilityCourant.HourglassControlStiffens)
#   in StabilityHourglass.ControlConservesMomentum and ControlResistsTheCheckerboard;
# - the 2-D cantilever's long runs (TotalLagrangianConservation.CantileverVibration,
#   StabilityJitter.JitteredCantilever) in StabilityCourant.SphCantilever2DLimitIsTheLinearisedLimit
#   and StabilityJitter.UniformStressResidualOfTheCorrectedForce;
# - the Courant bisections of the 3-D cylinder (StabilityCourant.SphCylinder3D / FemCylinder3D) in
#   their 2-D cantilever counterparts (the same harness, tests/common/stability_tools.h) and the
#   cylinder's smoke runs and FemDynamics.
# SAN_EXCLUDE= runs them too.
SAN_EXCLUDE ?= ^(FluidHydrostatic\.SettledPressureWithinThreePercentAndNoLeakage|FluidPoiseuille\.ProfileWithinTwoPercentAtL40|RigidWall\.ElasticBarBouncesOffTheWallWithItsKineticEnergy|FemLocking\.FullIntegrationLocksMeanDilatationDoesNot|StabilityHourglass\.AccuracyEffectOnTheCantileverIsSecondOrderSmall|TotalLagrangianConservation\.CantileverVibrationConservesEnergyOverTenPeriods|StabilityJitter\.JitteredCantileverStaysWithinTheDiscretisationError|StabilityCourant\.HourglassControlStiffensTheLimit|StabilityCourant\.SphCylinder3DCoarseLimitIsTheLinearisedLimit|StabilityCourant\.FemCylinder3DCoarseLimitIsBracketed)$$
RACE_LABELS ?= ^unit$$
RACE_TESTS ?= ^(StabilityTension\.UpdatedLagrangianStaysAffineInCompression|StabilityHourglass\.ControlConservesMomentum)$$
FUZZ_SECONDS ?= 60
# Only what the two labels run (not the regression and heavy suites): about a third less to compile.
SAN_TARGETS ?= sphfem unit_tests verification_tests
FUZZERS    := fuzz_case_reader fuzz_tolerances fuzz_pvd_series fuzz_history_table
# LeakSanitizer on: a leak is a finding (no suppression file; docs/DEVELOPING.md).
ASAN_ENV := ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:strict_init_order=1 \
            UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# ignore_noninstrumented_modules: libomp, libstdc++, VTK are not instrumented; Archer supplies
# OpenMP's synchronisation to TSan instead (docs/DEVELOPING.md).
RACE_ENV := OMP_NUM_THREADS=2 OMP_TOOL_LIBRARIES=$(ARCHER) ARCHER_OPTIONS=verbose=1 \
            TSAN_OPTIONS=ignore_noninstrumented_modules=1:halt_on_error=1:history_size=4

test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Release -DSPHFEM_SANITIZE=address -DSPHFEM_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build $(ASAN_BUILD) -j $(JOBS) --target $(SAN_TARGETS)
	cd $(ASAN_BUILD) && $(ASAN_ENV) OMP_NUM_THREADS=1 ctest -L '$(SAN_LABELS)' $(if $(SAN_EXCLUDE),-E '$(SAN_EXCLUDE)') --output-on-failure -j $(JOBS) --timeout 1500

test-race: deps
	cmake -S . -B $(RACE_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(CLANGXX) -DSPHFEM_SANITIZE=thread \
	      -DSPHFEM_WITH_DEALII=OFF -DSPHFEM_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build $(RACE_BUILD) -j $(JOBS) --target $(SAN_TARGETS)
	test -f $(ARCHER) || { echo "no $(ARCHER): install libomp-14-dev (scripts/install-deps.sh)"; exit 2; }
	cd $(RACE_BUILD) && $(RACE_ENV) ctest -L '$(RACE_LABELS)' --output-on-failure -j 1 --timeout 1500
	$(if $(RACE_TESTS),cd $(RACE_BUILD) && $(RACE_ENV) ctest -L '^verification$$' -R '$(RACE_TESTS)' --output-on-failure -j 1 --timeout 1500)

fuzz: deps
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(CLANGXX) -DSPHFEM_FUZZ=ON \
	      -DSPHFEM_WITH_DEALII=OFF -DSPHFEM_BUILD_TESTS=OFF -DSPHFEM_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzzers
	bash scripts/fuzz.sh --build $(FUZZ_BUILD) --seconds $(FUZZ_SECONDS) $(FUZZERS)

# Runs the default validation (reusing runs already done unless FORCE=1) and writes reports/out/index.html.
validate: build
	bash scripts/validate.sh $(if $(FORCE),--force,)

# Regenerates tests/gold/<case>/ on purpose (a reviewed commit); gold-spread remeasures the spread
# across thread counts and compiler flags that sets their tolerances (tests/gold/README.md).
gold: build
	bash scripts/make_gold.sh --build $(BUILD) --jobs $(JOBS)

gold-spread: build
	bash scripts/gold_spread.sh --jobs $(JOBS)

bench: build
	$(BUILD)/bin/sphfem_bench --benchmark_out=$(BUILD)/bench.json --benchmark_out_format=json

clean:
	rm -rf $(BUILD)
