# apprentice: the README's two commands are `make run` and `make test`.
CARGO ?= cargo

.PHONY: setup build install run test bench lint fmt clean whisper-eval whisper-install mediapipe-install

setup:
	@scripts/setup

build: setup
	$(CARGO) build --release

## The binary on the PATH (~/.cargo/bin, or PREFIX/bin): `apprentice` as the docs type it. It
## finds the bundled files (models, recordings, scripts) in this folder, where it was built, or
## wherever APPRENTICE_HOME says (a copy of them).
PREFIX ?=
install: setup
	$(CARGO) install --locked --path . $(if $(PREFIX),--root $(PREFIX))

## The main job on bundled defaults. The recogniser is Whisper base when its environment is
## installed (`make whisper-install`; the best held-out figures, README "Speech"), else
## PocketSphinx, which needs no Python. `make run ASR=whisper` installs the Whisper server's
## environment first (once; WHISPER_MODEL=tiny.en|base, default base) and the screen starts
## the server itself; ASR=pocketsphinx or pocketsphinx+whisper choose the others.
WHISPER_HOME ?= $(or $(APPRENTICE_WHISPER_HOME),$(or $(XDG_CACHE_HOME),$(HOME)/.cache)/apprentice/whisper)
ASR ?= $(if $(wildcard $(WHISPER_HOME)/venv/.requirements),whisper,pocketsphinx)
WHISPER_MODEL ?= base
run: setup
	$(if $(findstring whisper,$(ASR)),scripts/whisper-server --install-only --model $(WHISPER_MODEL))
	$(CARGO) run --release -- train --asr $(ASR) \
	  $(if $(findstring whisper,$(ASR)),--whisper-model $(WHISPER_MODEL))

## The Whisper server's environment and both models (~700 MB in ~/.cache/apprentice/whisper).
whisper-install:
	scripts/whisper-server --install-only --model base
	scripts/whisper-server --install-only --model tiny.en

## The tracker's environment for scripts/mediapipe-record (MediaPipe Pose, OpenCV, scikit-image;
## about 1.1 GB in ~/.cache/apprentice/mediapipe); without it the tracker's test is skipped.
mediapipe-install:
	scripts/mediapipe-install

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
	for m in tiny.en base tiny.en-hint base-hint; do for s in tune tune-all heldout heldout-joe heldout-phrasings; do \
	  echo "== $$m, $$s"; $(CARGO) run --quiet -- speech-eval --transcripts recordings/speech/whisper/$$m.tsv \
	    --manifest recordings/speech/$$s.tsv | sed -n '/^overall/,$$p'; done; done
	for m in tiny.en-hint base-hint; do for s in tune-all heldout heldout-joe heldout-phrasings; do \
	  echo "== pocketsphinx+$$m, $$s"; $(CARGO) run --quiet -- speech-eval --with-transcripts \
	    recordings/speech/whisper/$$m.tsv --manifest recordings/speech/$$s.tsv | sed -n '/^two recognisers/,+4p'; done; done

fmt:
	$(CARGO) fmt

lint:
	$(CARGO) clippy --all-targets -- -D warnings

clean:
	$(CARGO) clean
