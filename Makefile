# cube3 — the front door. `make` runs the tests; `make demo` the main job.
#
#   make demo                 render the default scene, shaded, with every model (errors, times,
#                             difference images), run the two section-6 experiments and print their
#                             headlines beside the paper's, export TRILIN vectors, simulate them,
#                             print the bound table
#   make test                 lint, tests (debug and release), HDL simulation
#   make hdl-sim [VECTORS=DIR] [VCD=1] [SIMS=icarus,verilator]
#   make bounds               the bound table (exhaustive search where affordable)

CARGO ?= cargo
OUT   ?= out
SIMS  ?= icarus,verilator
VCD   ?= 0
BIN   := target/release/cube3
# cargo-nextest when installed, cargo test otherwise.
TEST  := $(shell $(CARGO) nextest --version >/dev/null 2>&1 && echo "nextest run --no-fail-fast" || echo "test --no-fail-fast")
VCDFLAG := $(if $(filter 1,$(VCD)),--vcd,)

.PHONY: default build demo test lint test-debug test-release hdl-sim hdl-area bounds clean

default: test

# The whole workspace, so that the binary the release tests built is reused.
build:
	$(CARGO) build --release --workspace

demo: build
	rm -rf $(OUT)/demo
	$(BIN) demo --out $(OUT)/demo
	$(BIN) vectors --unit trilin --count 1000 --seed 1 --out $(OUT)/demo/vectors
	$(BIN) hdl-sim --vectors $(OUT)/demo/vectors --sim $(SIMS) $(VCDFLAG)
	$(BIN) bounds --table

test: lint test-debug test-release hdl-sim

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings

test-debug:
	$(CARGO) $(TEST) --workspace

test-release:
	$(CARGO) $(TEST) --workspace --release

# Without VECTORS: the regression of every registered unit (its sets at the
# default and non-default parameters, and the traffic captured from
# scenes/phantom.toml of every unit that scene's frame runs: `cube3 vectors
# --all`), each simulated under every simulator.
hdl-sim: build
ifdef VECTORS
	$(BIN) hdl-sim --vectors $(VECTORS) --sim $(SIMS) $(VCDFLAG)
else
	rm -rf $(OUT)/hdl-sim
	$(BIN) vectors --all --out $(OUT)/hdl-sim
	$(BIN) hdl-sim --vectors $(OUT)/hdl-sim --sim $(SIMS) $(VCDFLAG)
endif

# What each bit costs in area (needs yosys): out/area.csv.
hdl-area: build
	$(BIN) hdl-area --out $(OUT)/area.csv --work $(OUT)/area-build

bounds: build
	$(BIN) bounds --table

clean:
	$(CARGO) clean
	rm -rf $(OUT)
