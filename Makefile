# The two commands of the README: `make demo` (the main job) and `make test` (every test).
# Both set the workspace up first; scripts/setup.sh skips what has not changed.
.PHONY: setup demo test bench

setup:
	bash scripts/setup.sh

demo: setup
	bash scripts/demo.sh

test: setup
	bash scripts/test.sh

bench: setup
	bash scripts/bench.sh
