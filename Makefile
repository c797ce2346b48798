# One entry point per job. Every target installs on first use, so a fresh clone needs nothing else.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
DATA   ?= $(if $(ROADTRACK_DATA),$(ROADTRACK_DATA),../shared/data)
# Benchmarks and tests run single-threaded (conventions.md, "Timing").
THREADS := OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1

.PHONY: install demo test test-fast stress lint bench validate peers clean regress table1 table2 table3 table4 tables train-synth train-traf

install: $(STAMP)

# Test-only references, installed with --no-deps: trackeval hard-requires opencv-python (it
# clashes with our headless build), pyrvo an unrelated simulator, filterpy matplotlib.
$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	$(PY) -m pip install -q --no-deps trackeval==1.3.0 pyrvo==0.4.3 filterpy==2.0.0
	touch $(STAMP)

demo: install
	$(THREADS) $(VENV)/bin/harness demo --no-progress

test: install
	$(THREADS) $(PY) -m pytest -q

# The suite without the tests marked `slow` (more than about 2 s each): for the edit-test loop.
test-fast: install
	$(THREADS) $(PY) -m pytest -q -m "not slow"

# The fault-injection probes end to end on small data: interrupts and kills of real runs,
# cache and run-folder damage, bad inputs and parameters (docs/reliability.md). `make test`
# runs them too, so CI does.
stress: install
	$(THREADS) $(PY) -m pytest -q tests/test_reliability_*.py

lint: install
	$(VENV)/bin/ruff check .

bench: install
	$(THREADS) $(VENV)/bin/harness bench --scorer --data-root $(DATA) --json results/bench/scorer.json
	$(THREADS) $(VENV)/bin/harness bench --motion constvel,socialforce,rvo,simcai --dataset mot15 \
	  --data-root $(DATA) --sequences KITTI-13,KITTI-17,TUD-Campus,TUD-Stadtmitte,Venice-2 \
	  --detections public:det_frcnn.txt --json results/bench/mot15.json
	$(THREADS) $(VENV)/bin/harness bench --motion constvel,socialforce,rvo,simcai --dataset mot17 \
	  --data-root $(DATA) --json results/bench/mot17.json
	$(THREADS) $(VENV)/bin/harness bench --motion constvel,socialforce,rvo,simcai --dataset traf \
	  --data-root $(DATA) --json results/bench/traf.json
	$(THREADS) $(VENV)/bin/harness bench --scaling --repeats 5 --json results/bench/scaling.json
	$(THREADS) $(VENV)/bin/harness bench --detections gt-noise:mot17-frcnn --dataset mot17 \
	  --data-root $(DATA) --json results/bench/gtnoise.json
	$(THREADS) $(VENV)/bin/harness bench --prediction --dataset traf --fps 30 --data-root $(DATA) \
	  --json results/bench/prediction-traf.json
	$(THREADS) $(VENV)/bin/harness bench --prediction --dataset synth --sequences dense-100,crowd-300 \
	  --json results/bench/prediction-synth.json

# How far simulated detections are from real ones (docs/detections.md): leave one sequence out.
validate: install
	$(THREADS) $(VENV)/bin/harness detect validate --dataset mot17 --detections public --loso \
	  --seeds 3 --data-root $(DATA) --json results/validate/mot17.json
	$(THREADS) $(VENV)/bin/harness detect validate --dataset mot15 --detections public:det.txt \
	  --loso --seeds 3 --data-root $(DATA) --json results/validate/mot15.json

# The paper's tables: results/tables/tableN.{md,csv,tex}, Markdown printed. The data root is
# $(DATA), as for bench and the tests: $ROADTRACK_DATA, else ../shared/data beside the clone
# (without --data-root, `harness table` reads configs/paper.yaml's data_root: data/ in the clone).
# configs/paper.yaml's Table IV names the learned model trained on TRAF (make train-traf), so
# every table target needs its weights: they are trained once (about 15 s), not committed.
results/models/learned-traf.npz:
	$(MAKE) train-traf

table1 table2 table3 table4: install results/models/learned-traf.npz
	$(THREADS) $(VENV)/bin/harness table $(subst table,,$@) --config configs/paper.yaml \
	  --data-root $(DATA) --no-progress

tables: table1 table2 table3 table4

# CI's regression check: a small real config against the committed baseline. Refresh the
# baseline (only when a change of numbers is intended) with REGRESS_FLAGS=--update.
regress: install
	$(THREADS) $(VENV)/bin/harness regress --baseline results/baselines/ci.json \
	  --config configs/ci.yaml --no-progress $(REGRESS_FLAGS)

# Peer trackers (roboflow `trackers` 2.6.1) on the same detections, in their own venv: it
# hard-requires opencv-python, so it is never a dependency of ours. Then our scorer scores them.
peers: install
	test -x .venv-peers/bin/python || ($(PYTHON) -m venv .venv-peers && .venv-peers/bin/pip install -q trackers==2.6.1)
	for d in MOT15 MOT17; do $(THREADS) .venv-peers/bin/python tools/peers.py --data-root $(DATA) --dataset $$d --out results/peers; done
	for t in SORTTracker ByteTrackTracker; do \
	  $(VENV)/bin/harness score --benchmark MOT17 --gt-root $(DATA)/MOT17/train --tracker-dir results/peers/MOT17-train/$$t/data | tail -1; done

# The learned motion model (docs/learned.md). train-synth regenerates the shipped weights,
# trackers/motion/weights/synth.npz, from synth scenes that are not the held-out test presets
# (dense-100 and crowd-300 with seed 0): about 40 s on 2 cores. train-traf trains on TRAF's
# train sequences, validated on TRAF53_2, for the held-out TRAF benchmark. Both train on the
# one-step loss (--horizons 1): trained on 10 and 30 frame constant-velocity rollouts the
# model runs away when called every frame on its own predictions (docs/learned.md).
train-synth: install
	$(THREADS) $(VENV)/bin/harness train-motion --dataset synth \
	  --train-sequences urban-30,dense-100-seed1,crowd-300-seed1 \
	  --val-sequences dense-100-seed2,crowd-300-seed2 --horizons 1 --epochs 60 --seed 0 \
	  --no-progress --out trackers/motion/weights/synth.npz

train-traf: install
	$(THREADS) $(VENV)/bin/harness train-motion --dataset traf --data-root $(DATA) --fps 30 \
	  --train-sequences TRAF29,TRAF53_1 --val-sequences TRAF53_2 --horizons 1 --epochs 60 \
	  --window 22 --history 22 --seed 0 --no-progress --out results/models/learned-traf.npz

clean:
	rm -rf $(VENV) .venv-peers build dist *.egg-info results/demo results/bench results/peers
