# privnav: set-up, demo and tests. Every target sets up first, idempotently.
PY      := .venv/bin/python
PIP     := .venv/bin/pip
STAMP   := .venv/.privnav-installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl
# A shared 2-core machine: one OpenMP thread per process, sleeping when idle (perception.threads).
export OMP_NUM_THREADS ?= 1
export OMP_WAIT_POLICY ?= PASSIVE

.PHONY: setup system demo test test-slow lint format clean models models3d models-classic models3d-classic table2d table2d-classic table3d table3d-classic tablenav tablenav-classic privacy attacker baseline choose-confidence choose-confidence-classic agents

setup: system $(STAMP)

# System libraries: EGL/Mesa for offscreen rendering, OSMesa as fallback, libusb for open3d.
SYSTEM_PKGS := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libusb-1.0-0 libgomp1
system:
	@missing=$$(for p in $(SYSTEM_PKGS); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing system packages: $$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv .venv
	$(PIP) install -q --upgrade pip
	# torch first, alone, so pip takes the pinned CPU build and never a CUDA one.
	$(PIP) install -q torch==2.13.0
	$(PIP) install -q -e ".[test,rl]"
	$(PIP) install -q --no-deps pyrender==0.1.45
	touch $(STAMP)

# The main job: the lab preset mapped with the shipped perception, then chair, sofa, table
# and door grounded, reached and scored; prints the Table IV-style table and the report path.
demo: setup
	.venv/bin/privnav demo --out out/demo

lint: setup
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .

format: setup
	.venv/bin/ruff format .
	.venv/bin/ruff check --fix .

test: setup lint
	$(PY) -m pytest -q

test-slow: setup
	$(PY) -m pytest -q -m slow || [ $$? -eq 5 ]  # 5: no test is marked slow yet

# The shipped model set (assets/models): every 2D model trained on `home`-style scenes (colours
# shared across classes, as in real homes) with one budget, the plateau recipe (AdamW, a rate cut
# on each validation plateau, a stop on the third; depth noise on half the frames, class-balanced
# CE, precise BatchNorm; two queues in parallel, one torch thread each; `ours` in its separable
# variant since round 28, issue 13's cheaper network), stripped of optimiser state, fp16; then the fixture figures the tests check, the 3D refinements (models3d) and the
# set's confidence bars (choose-confidence). About 5 h on a 2-core CPU; the runs resume.
H2D       := out/home
H2DTRAIN  := .venv/bin/privnav train2d --data $(H2D)/train --val $(H2D)/val --epochs 40 --batch-size 8 \
             --lr 2e-3 --seed 0 --threads 1 --patience 2 --depth-noise 0.5 --class-balance 0.5
models: setup
	.venv/bin/privnav data gen --seeds 0-59 --frames-per-scene 25 --split train --style home --out $(H2D)/train
	.venv/bin/privnav data gen --seeds 1000-1009 --frames-per-scene 20 --split val --style home --out $(H2D)/val
	( $(H2DTRAIN) --model ours --separable --out $(H2D)/runs/ours_separable && \
	  $(H2DTRAIN) --model ulr_only --out $(H2D)/runs/ulr_only ) & p1=$$!; \
	( $(H2DTRAIN) --model depth_only --out $(H2D)/runs/depth_only && \
	  $(H2DTRAIN) --model rgbd_fusion --out $(H2D)/runs/rgbd_fusion && \
	  $(H2DTRAIN) --model rgbd_hr --out $(H2D)/runs/rgbd_hr ) & p2=$$!; wait $$p1 && wait $$p2
	.venv/bin/privnav export2d --run $(H2D)/runs/ours_separable --out assets/models/ours.pt
	for m in ulr_only depth_only rgbd_fusion rgbd_hr; do \
	  .venv/bin/privnav export2d --run $(H2D)/runs/$$m --out assets/models/$$m.pt || exit 1; done
	.venv/bin/privnav data gen --seeds 2000-2001 --frames-per-scene 8 --split fixture --style home --out $(H2D)/fixture
	.venv/bin/privnav fixture2d --data $(H2D)/fixture
	$(MAKE) models3d
	$(MAKE) choose-confidence  # the set's confidence bars belong to its checkpoints

# The shipped 3D refinements (assets/models/refine3d*.pt) on top of the shipped `ours`: survey
# and lift 80 home-style scenes the 2D models never saw (cached), then train both variants in
# parallel. About 25 min on a 2-core CPU (lifting 80 scenes about 10, training about 15).
H3DTRAIN := .venv/bin/privnav train3d --train-seeds 3000-3079 --val-seeds 1000-1004 --style home \
            --cache $(H2D)/maps3d --epochs 16 --seed 0 --threads 1
models3d: setup
	.venv/bin/privnav data lift --seeds 3000-3079 --style home --cache $(H2D)/maps3d
	.venv/bin/privnav data lift --seeds 1000-1004 --style home --cache $(H2D)/maps3d
	$(H3DTRAIN) --variant full --out $(H2D)/runs/refine3d & p1=$$!; \
	  $(H3DTRAIN) --variant nolift --out $(H2D)/runs/refine3d_nolift & p2=$$!; wait $$p1 && wait $$p2
	.venv/bin/privnav export3d --run $(H2D)/runs/refine3d --out assets/models/refine3d.pt
	.venv/bin/privnav export3d --run $(H2D)/runs/refine3d_nolift --out assets/models/refine3d_nolift.pt

# The classic set (assets/models/classic, shipped until round 27): the same recipe on
# `classic`-style scenes, where each class has colours of its own (the class code that 16x12
# colour then carries is why the home set replaced it). About 2.5 h on round 24's 2-core machine.
DATA  := out/data
RUNS  := out/runs
CLASSIC := assets/models/classic
TRAIN := .venv/bin/privnav train2d --data $(DATA)/train --val $(DATA)/val --epochs 40 --batch-size 8 \
         --lr 2e-3 --seed 0 --threads 1 --patience 2 --depth-noise 0.5 --class-balance 0.5
models-classic: setup
	.venv/bin/privnav data gen --seeds 0-59 --frames-per-scene 25 --split train --style classic --out $(DATA)/train
	.venv/bin/privnav data gen --seeds 1000-1009 --frames-per-scene 20 --split val --style classic --out $(DATA)/val
	( $(TRAIN) --model ours --out $(RUNS)/ours && $(TRAIN) --model ulr_only --out $(RUNS)/ulr_only ) & p1=$$!; \
	( $(TRAIN) --model depth_only --out $(RUNS)/depth_only && $(TRAIN) --model rgbd_fusion --out $(RUNS)/rgbd_fusion \
	  && $(TRAIN) --model rgbd_hr --out $(RUNS)/rgbd_hr ) & p2=$$!; wait $$p1 && wait $$p2
	for m in ours ulr_only depth_only rgbd_fusion rgbd_hr; do \
	  .venv/bin/privnav export2d --run $(RUNS)/$$m --out $(CLASSIC)/$$m.pt || exit 1; done
	$(MAKE) models3d-classic
	$(MAKE) choose-confidence-classic

MAPS    := out/maps3d
TRAIN3D := .venv/bin/privnav train3d --train-seeds 3000-3079 --val-seeds 1000-1004 --style classic \
           --model2d $(CLASSIC)/ours.pt --cache $(MAPS) --epochs 16 --seed 0 --threads 1
models3d-classic: setup
	.venv/bin/privnav data lift --seeds 3000-3079 --style classic --model2d $(CLASSIC)/ours.pt --cache $(MAPS)
	.venv/bin/privnav data lift --seeds 1000-1004 --style classic --model2d $(CLASSIC)/ours.pt --cache $(MAPS)
	$(TRAIN3D) --variant full --out $(RUNS)/refine3d & p1=$$!; \
	  $(TRAIN3D) --variant nolift --out $(RUNS)/refine3d_nolift & p2=$$!; wait $$p1 && wait $$p2
	.venv/bin/privnav export3d --run $(RUNS)/refine3d --out $(CLASSIC)/refine3d.pt
	.venv/bin/privnav export3d --run $(RUNS)/refine3d_nolift --out $(CLASSIC)/refine3d_nolift.pt

# The testbed's Table I: every model on the held-out test split (20 scenes) in `home`, and the
# same viewpoints in `shifted`, the style no model was trained on (the zero-shot column).
# Result files are named by style: `_home` the shipped set's, no suffix the classic set's.
table2d: setup
	.venv/bin/privnav data gen --seeds 2000-2019 --frames-per-scene 20 --split test --style home --out $(H2D)/test
	.venv/bin/privnav data gen --seeds 2000-2019 --frames-per-scene 20 --split test --style shifted \
	  --out $(H2D)/test_shifted
	.venv/bin/privnav report2d --data $(H2D)/test --zero-shot $(H2D)/test_shifted \
	  --out docs/perception2d_home.md --figures docs/img/perception2d_home

table2d-classic: setup
	.venv/bin/privnav data gen --seeds 2000-2019 --frames-per-scene 20 --split test --style classic --out $(DATA)/test
	.venv/bin/privnav data gen --seeds 2000-2019 --frames-per-scene 20 --split test --style shifted \
	  --out $(DATA)/test_shifted
	.venv/bin/privnav report2d --data $(DATA)/test --zero-shot $(DATA)/test_shifted --models $(CLASSIC) \
	  --out docs/perception2d.md --figures docs/img/perception2d

# The testbed's Table II and its ablation: 12 held-out scenes, surveyed and mapped.
table3d: setup
	.venv/bin/privnav report3d --scenes 2000-2011 --out docs/perception3d_home.md

table3d-classic: setup
	.venv/bin/privnav report3d --scenes 2000-2011 --style classic --models $(CLASSIC) --out docs/perception3d.md

# README's multi-room navigation table: 12 test apartments (8000-8011) x 5 perception models x
# depth noise off/on, with the shipped set and its bars; its summary is committed as
# docs/results/multiroom_home.json (the classic set's, tablenav-classic, as multiroom.json).
tablenav: setup
	.venv/bin/privnav run assets/experiments/multiroom_home.yaml --out out/multiroom_home --workers 2 --resume
	cp out/multiroom_home/summary.json docs/results/multiroom_home.json
	cp out/multiroom_home/summary.md docs/results/multiroom_home.md

tablenav-classic: setup
	.venv/bin/privnav run assets/experiments/multiroom.yaml --out out/multiroom --workers 2 --resume
	cp out/multiroom/summary.json docs/results/multiroom.json
	cp out/multiroom/summary.md docs/results/multiroom.md

# The shipped set's confidence bars: validation scenes 1000-1023 run with no bar, each
# mapping's bar (flat, by cluster size, by class) chosen by F1 into assets/models/min_confidence.json
# (envs.mission.confidence_bars). The sweep's summary is stamped with the code's commit: README
# cites earlier sweeps by file, so a re-run must not overwrite them.
choose-confidence: setup
	.venv/bin/privnav run assets/experiments/validation_home.yaml --out out/validation_home --workers 2 --resume
	.venv/bin/privnav choose-confidence out/validation_home/results.jsonl --out assets/models/min_confidence.json
	cp out/validation_home/summary.json docs/results/validation_home_$$(git rev-parse --short HEAD).json

choose-confidence-classic: setup
	.venv/bin/privnav run assets/experiments/validation.yaml --out out/validation --workers 2 --resume
	.venv/bin/privnav choose-confidence out/validation/results.jsonl --out $(CLASSIC)/min_confidence.json

# The privacy audit (Table III(a)), its resolution sweep (the positive control) and the learned
# attacker's rows: docs/privacy/privacy.md, privacy.json, report.html, inputs.png and sweep.png,
# with the shipped attackers (assets/models/attacker_*.pt, `make attacker`). About 6 min on 2 shared cores.
SWEEP := 16x12,24x18,32x24,48x36,64x48,96x72,128x96,160x120,320x240,640x480
privacy: setup
	.venv/bin/privnav privacy-audit --frames 20 --seed 0 --resolutions $(SWEEP) --out docs/privacy

# The audit's learned attackers (privileged: trained on HR pairs), one per input resolution, on
# privacy-preset scenes 100-299 (the audit's scene is seed 0): assets/models/attacker_WxH.pt.
# About 25 min on a 2-core CPU beside another job (rendering 2000 views about 3, each attacker about 4).
attacker: setup
	.venv/bin/privnav train-attacker --resolutions 16x12,32x24,64x48,96x72,128x96 --train-seeds 100-299 \
	  --views-per-scene 10 --steps 2000 --seed 0 --out assets/models

# The agents (README, "Agents"): PPO on the curriculum (200,000 steps; 70 min here beside
# other jobs, `--resume` continues a stopped run), then PPO, the random agent and the modular
# agent on their held-out episodes (assets/agents/*_test.json.gz), into docs/results/agents_*.json.
AGENT_RUN := out/agents/ppo_curriculum
agents: setup
	.venv/bin/privnav train-agent --env-config assets/agents/curriculum.yaml --steps 200000 --out $(AGENT_RUN) \
	  $$( [ -d $(AGENT_RUN)/checkpoints ] && echo --resume )
	cp $(AGENT_RUN)/curve.png docs/img/agents_ppo_curve.png
	.venv/bin/privnav eval-agent --agent sb3:$(AGENT_RUN) --episodes assets/agents/curriculum_test.json.gz \
	  --max-steps 100 --json > docs/results/agents_ppo.json
	.venv/bin/privnav eval-agent --agent random --episodes assets/agents/curriculum_test.json.gz \
	  --max-steps 100 --json > docs/results/agents_random.json
	.venv/bin/privnav eval-agent --agent modular --episodes assets/agents/modular_test.json.gz \
	  --json > docs/results/agents_modular_home.json

# Re-record the regression baseline (assets/baselines/small.json) after a deliberate change.
baseline: setup
	rm -rf out/small
	.venv/bin/privnav run assets/experiments/small.yaml --out out/small
	cp out/small/summary.json assets/baselines/small.json

clean:
	rm -rf .venv out .pytest_cache
