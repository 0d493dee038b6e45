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

build:
	$(CARGO) build --release -p cube3-cli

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

# Without VECTORS: fresh vectors at the default and one non-default
# parameter set, and every unit's traffic captured from scenes/phantom.toml,
# each simulated under every simulator.
hdl-sim: build
ifdef VECTORS
	$(BIN) hdl-sim --vectors $(VECTORS) --sim $(SIMS) $(VCDFLAG)
else
	rm -rf $(OUT)/hdl-sim
	$(BIN) vectors --unit trilin --count 2000 --seed 1 --out $(OUT)/hdl-sim/default
	$(BIN) vectors --unit trilin --count 2000 --seed 2 --voxel-bits 12 --weight-bits 6 --guard-bits 2 \
		--z-quant trunc --x-quant half-even --y-quant half-up --out $(OUT)/hdl-sim/v12_w6_g2_mixed
	$(BIN) vectors --unit trilin --internal --count 1000 --seed 3 --out $(OUT)/hdl-sim/trilin_internal
	$(BIN) vectors --unit rpc_tree --internal --leaves 16 --count 500 --seed 4 --out $(OUT)/hdl-sim/rpc_tree_internal
	for u in abc6 abc26 abc10 rpc_node rpc_tree template cfb_addr; do $(BIN) vectors --unit $$u --count 1000 --seed 1 --out $(OUT)/hdl-sim/$$u || exit 1; done
	for op in max min sum first; do $(BIN) vectors --unit rpc_op --op $$op --count 1000 --seed 1 --out $(OUT)/hdl-sim/rpc_op_$$op || exit 1; done
	$(BIN) vectors --unit rpc_op --op sum --sample-bits 4 --out $(OUT)/hdl-sim/rpc_op_sum_s4
	$(BIN) vectors --unit classify --sample-bits 12 --sample-frac 4 --out $(OUT)/hdl-sim/classify
	$(BIN) vectors --unit shade --count 1000 --seed 1 --out $(OUT)/hdl-sim/shade
	$(BIN) vectors --unit shade --count 1000 --seed 2 --gradient 26 --sample-bits 12 --shininess 64 --rsqrt-bits 8 --out $(OUT)/hdl-sim/shade_g26
	for u in trilin abc10 shade classify rpc_node rpc_tree template cfb_addr; do $(BIN) vectors --unit $$u --from-scene scenes/phantom.toml --count 500 --seed 1 --out $(OUT)/hdl-sim/scene_$$u || exit 1; done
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
