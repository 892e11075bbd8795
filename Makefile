# apprentice: the README's two commands are `make run` and `make test`.
CARGO ?= cargo

.PHONY: setup build run test bench lint fmt clean whisper-eval whisper-install

setup:
	@scripts/setup

build: setup
	$(CARGO) build --release

## The main job on bundled defaults. `make run ASR=whisper` installs the Whisper server's
## environment first (once; WHISPER_MODEL=tiny.en|base, default base) and the screen starts
## the server itself.
ASR ?=
WHISPER_MODEL ?= base
run: setup
	$(if $(filter whisper,$(ASR)),scripts/whisper-server --install-only --model $(WHISPER_MODEL))
	$(CARGO) run --release -- train $(if $(ASR),--asr $(ASR)) \
	  $(if $(filter whisper,$(ASR)),--whisper-model $(WHISPER_MODEL))

## The Whisper server's environment and both models (~700 MB in ~/.cache/apprentice/whisper).
whisper-install:
	scripts/whisper-server --install-only --model base
	scripts/whisper-server --install-only --model tiny.en

## Everything CI checks. Built without incremental caches, which a clean clone has no use for
## (about a minute less on 2 cores); `cargo test` keeps them for the edit-test loop, so switching
## between the two rebuilds the project's own crate once (not its dependencies).
test: export CARGO_INCREMENTAL = 0
test: setup
	$(CARGO) fmt --check
	$(CARGO) clippy --all-targets -- -D warnings
	$(CARGO) test

## Speed targets (criterion).
bench: setup
	$(CARGO) bench

## A Whisper server through the OpenAI-compatible backend (not in `test`: its environment is
## ~800 MB): installs it, tests it, regenerates recordings/speech/whisper/*.tsv, stops it, and
## prints the figures of docs/speech.md from the transcripts.
whisper-eval: setup
	scripts/make-whisper-transcripts --test
	git diff --stat -- recordings/speech/whisper
	for m in tiny.en base tiny.en-hint base-hint; do for s in tune heldout heldout-joe; do echo "== $$m, $$s"; \
	  $(CARGO) run --quiet -- speech-eval --transcripts recordings/speech/whisper/$$m.tsv \
	    --manifest recordings/speech/$$s.tsv | sed -n '/^overall/,$$p'; done; done

fmt:
	$(CARGO) fmt

lint:
	$(CARGO) clippy --all-targets -- -D warnings

clean:
	$(CARGO) clean
