# apprentice: the README's two commands are `make run` and `make test`.
CARGO ?= cargo

.PHONY: setup build run test bench lint fmt clean

setup:
	@scripts/setup

build: setup
	$(CARGO) build --release

## The main job on bundled defaults.
run: setup
	$(CARGO) run --release -- train

## Everything CI checks.
test: setup
	$(CARGO) fmt --check
	$(CARGO) clippy --all-targets -- -D warnings
	$(CARGO) test

## Speed targets (criterion).
bench: setup
	$(CARGO) bench

fmt:
	$(CARGO) fmt

lint:
	$(CARGO) clippy --all-targets -- -D warnings

clean:
	$(CARGO) clean
