# gohome: the two commands a fresh Debian 12 machine needs are `make demo` and `make test`.
# Each target does set-up and build first when needed.
SHELL := /bin/bash
ROOT  := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
ENV   := source $(ROOT)/scripts/env.sh

.PHONY: setup build test sanitize fuzz demo bench train clean help

help:
	@echo "make setup  - install apt packages and .venv (idempotent)"
	@echo "make build  - build the catkin workspace .ws/ and the Python bindings"
	@echo "make test   - every test suite (gtest, rostest, pytest, install space, pip package, sanitizers); fails if any fails or none ran"
	@echo "make sanitize - the core gtests and a predictor run under ASan+UBSan (.build-sanitize/)"
	@echo "make fuzz   - each libFuzzer harness for FUZZ_SECONDS (default 600; clang; .build-fuzz/)"
	@echo "make demo   - run the demo on bundled defaults"
	@echo "make bench  - per-stage timings (bench_pipeline), then C++ vs torch, TorchScript, ONNX Runtime"
	@echo "make train  - go on training the bundled model for BUDGET (default 150m; docs/training.md)"

setup:
	@$(ROOT)/scripts/setup.sh

build: setup
	@$(ROOT)/scripts/build.sh

test: build
	@$(ROOT)/scripts/run_tests.sh

sanitize: setup
	@$(ROOT)/scripts/sanitize.sh

FUZZ_SECONDS ?= 600
fuzz: setup
	@$(ROOT)/scripts/fuzz.sh $(FUZZ_SECONDS)

demo: build
	@$(ENV) && $(ROOT)/scripts/demo.sh

bench: build
	@$(ENV) && $(ROOT)/scripts/bench.sh && cd $(ROOT)/training && python $(ROOT)/bench/compare_backends.py

BUDGET ?= 150m
train: build
	@$(ROOT)/scripts/train_default_model.sh --budget $(BUDGET)

clean:
	rm -rf $(ROOT)/.ws $(ROOT)/.build-sanitize $(ROOT)/.build-sanitize.log $(ROOT)/.build-fuzz $(ROOT)/.build-fuzz.log
