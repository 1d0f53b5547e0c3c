# The README's commands. Everything is set up from scratch with python3, pip and make only.
#   make demo   the main job: two live WE episodes over ROS, then we, mda and passthrough offline
#   make test   lint, Dockerfile lint, colcon build + colcon test of a copy of ros2_ws/src outside
#               the repository, pytest tests/
#   make bench  benchmarks, one JSON object per line
#   make setup  (idempotent) the .venv with every pinned dependency (real ROS 2 Jazzy from the
#               ros-jazzy-* wheels included) and every package of ros2_ws/src

VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip --disable-pip-version-check
STAMP  := $(VENV)/.setup-complete
PKGS   := we_common sim_operator we_filter we_bags hand_tracker robot_policy sim_robot we_evaluation we_bringup
SETUPS := $(foreach p,$(PKGS),ros2_ws/src/$(p)/setup.py ros2_ws/src/$(p)/setup.cfg)
COLCON   := $(CURDIR)/$(VENV)/bin/colcon
COLCON_Q := --event-handlers console_cohesion- status- summary+

.PHONY: setup demo pipeline test bench lint format docs clean table1 table1-adaptive table1-whole tracker-table sweep figures tracker-noise results operator-sweep operator-noise solvers

setup: $(STAMP)

$(STAMP): requirements.txt constraints.txt requirements-mediapipe.txt $(SETUPS)
	test -x $(PY) || python3 -m venv $(VENV)
	$(PIP) install --quiet pip==24.2
	$(PIP) install --quiet -r requirements.txt -c constraints.txt
	# Without its dependencies: they would pull opencv-contrib-python and jax (see requirements.txt).
	$(PIP) install --quiet --no-deps -r requirements-mediapipe.txt
	$(PIP) install --quiet --no-deps --no-build-isolation --use-pep517 \
		$(foreach p,$(PKGS),-e ros2_ws/src/$(p))
	# The real rclpy of the ros-jazzy-* wheels: the node tests have no fallback.
	$(PY) -c "import rclpy"
	touch $(STAMP)

# Shared control, live and then offline (at most 3 minutes on 2 cores after set-up):
# 1. two live WE episodes over ROS: the simulated operator, robot_policy, we_filter and sim_robot
#    as separate processes, episode after episode (one progress line each: outcome, duration,
#    Eq. 7, Eq. 8); out/demo/live: episodes.mp4 (rendered from the bag), plots/episode_<n>.png,
#    summary.json, bag/, logs/;
# 2. the offline comparison of we, mda and passthrough, 10 episodes each, sim_robot's 60 s time
#    limit; out/demo/offline: table.md (printed last), summary.json, figures.
# The full Table I: make table1.
demo: setup
	$(VENV)/bin/we_pipeline --operator model --episodes 2 --mode we --seed 0 \
		--out out/demo/live --overwrite
	$(VENV)/bin/we_eval --modes we mda passthrough --episodes 10 --seed 0 --time-limit 60 \
		--out out/demo/offline --no-bags

# The live pipeline: an operator (OPERATOR=model, the simulated one; OPERATOR=hand: hand_tracker on
# a video made from the hand photographs), robot_policy, we_filter and sim_robot as separate
# processes in /teleop, every topic recorded; EPISODES episodes (the nodes reset between them),
# then the summary of the bag, the episode video and plots. Output in out/pipeline (bag/, logs/,
# episodes.mp4, plots/, summary.json), replaced on each run. E.g. make pipeline EPISODES=5 MODE=mda
EPISODES ?= 2
MODE     ?= we
OPERATOR ?= model
pipeline: setup
	$(VENV)/bin/we_pipeline --operator $(OPERATOR) --episodes $(EPISODES) --mode $(MODE) \
		--out out/pipeline --overwrite

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: setup
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

# Each package's tests run once, under colcon test (as they would in a ROS workspace), in a
# workspace outside the repository that holds only a fresh copy of ros2_ws/src
# (tests/standalone/we_standalone.py: `prepare` makes it, `path` prints where). There the pytest
# plugin we_standalone keeps the tests from importing the repository's editable installs and
# records where each module came from. pytest over tests/ comes last, so its summary closes the
# output, and it fails when a package test failed or came from elsewhere
# (tests/test_colcon_workspace.py reads the copy's build/<pkg>/pytest.xml and import_origins.json;
# WE_FILTER_REQUIRE_COLCON=1 makes a missing build or report a failure instead of a skip).
# colcon test runs in two queues at once, one package each at a time (`we_standalone.py test`:
# colcon's scheduler waited for dependencies' tests and left a core idle). pytest lists its 15
# slowest tests before its summary (CI's budget: 10 minutes with set-up).
# `cd ros2_ws && colcon build` still builds the repository's own workspace for development.
STANDALONE   := tests/standalone/we_standalone.py
STANDALONE_WS = $(shell python3 $(STANDALONE) path)

test: lint
	$(VENV)/bin/hadolint docker/Dockerfile
	python3 $(STANDALONE) prepare
	cd $(STANDALONE_WS) && $(COLCON) build $(COLCON_Q)
	cd $(STANDALONE_WS) && WE_SHARED_DIR=$(abspath $(CURDIR)/../shared) PYTHONPATH=$(CURDIR)/tests/standalone$${PYTHONPATH:+:$$PYTHONPATH} \
		PYTEST_PLUGINS=we_standalone \
		python3 $(CURDIR)/$(STANDALONE) test $(COLCON) $(COLCON_Q) && { $(COLCON) test-result --verbose || true; }
	WE_FILTER_REQUIRE_COLCON=1 WE_FILTER_COLCON_WS=$(STANDALONE_WS) $(PY) -m pytest tests --durations=15

# The evaluation's figures of docs/evaluation.md, one command each (times on 2 cores in
# docs/evaluation.md). Outputs in out/<target>.
# RESULTS: where the figure targets write (out/; `make results` writes the committed results/).
RESULTS        ?= out
TABLE1_MODES   := we we_numeric mda mda_per_dof mda_scaled ocip_robot mig passthrough autonomy
TABLE1_EPISODES ?= 90
TABLE1_SEEDS   ?= 0 1 2
OPSWEEP_EPISODES ?= 30
OPSWEEP_MODES  ?= we we_numeric passthrough
OPSWEEP_PARAMS ?= --operator-param overspeed_rate=0.3,3 --operator-param overspeed_factor=2.5,5
EVAL_FLAGS     ?=
table1: setup
	$(VENV)/bin/we_eval --modes $(TABLE1_MODES) --episodes $(TABLE1_EPISODES) \
		--seeds $(TABLE1_SEEDS) --out $(RESULTS)/table1 --no-bags $(EVAL_FLAGS)
# WE, we_numeric and pass-through, pair by pair, with the aggressive operator's over-fast bursts
# made frequent and large (the scenario where aggression can knock the object over).
operator-sweep: setup
	$(VENV)/bin/we_sweep --modes $(OPSWEEP_MODES) --profiles aggressive $(OPSWEEP_PARAMS) \
		--episodes $(OPSWEEP_EPISODES) --seed 0 --out $(RESULTS)/operator-sweep --no-plots
# The hand's tremor and the reaction delay of the aggressive operator, we against pass-through.
NOISE_EPISODES ?= 30
operator-noise: setup
	$(VENV)/bin/we_sweep --modes we passthrough --profiles aggressive \
		--operator-param tremor=0.008,0.03 --operator-param reaction_delay=0.25,0.6 \
		--episodes $(NOISE_EPISODES) --seed 0 --out $(RESULTS)/operator-noise --no-plots
# we_numeric's solvers (SLSQP, trust-constr) and epsilon (0, 1e-6, 1e-3); trust-constr took 2-10x
# SLSQP's wall time per step in results/solvers (episodes.csv, wall_time / steps).
SOLVER_MODES    ?= we_numeric we_numeric_eps1e-6 we_numeric_eps1e-3 we_numeric_tc \
	we_numeric_tc_eps1e-6 we_numeric_tc_eps1e-3
SOLVER_EPISODES ?= 30
solvers: setup
	$(VENV)/bin/we_eval --modes $(SOLVER_MODES) --episodes $(SOLVER_EPISODES) --seed 0 \
		--out $(RESULTS)/solvers --no-bags $(EVAL_FLAGS)
# The committed runs of results/ (their sizes: what fitted on the loaded 2-core machine of issue
# 20; the full sizes are the defaults above), then `make docs`.
results: setup
	$(MAKE) table1 RESULTS=results TABLE1_EPISODES=30 \
		EVAL_FLAGS="--no-plots --no-episode-list"
	$(MAKE) operator-sweep RESULTS=results OPSWEEP_EPISODES=16 \
		OPSWEEP_PARAMS="--operator-param overspeed_rate=3 --operator-param overspeed_factor=2.5,5"
	$(MAKE) operator-noise RESULTS=results NOISE_EPISODES=6
	$(MAKE) solvers RESULTS=results SOLVER_EPISODES=3 EVAL_FLAGS="--no-plots --no-episode-list"
	$(MAKE) docs
table1-adaptive: setup
	$(VENV)/bin/we_eval --modes we mda ocip_robot passthrough --episodes 30 --seed 0 \
		--adaptive --out out/table1-adaptive --no-bags
table1-whole: setup
	$(VENV)/bin/we_eval --modes we we_numeric mda --episodes 90 --seed 0 --whole-action \
		--out out/table1-whole --no-bags
tracker-table: setup
	$(VENV)/bin/we_eval --modes we we_numeric mda passthrough --episodes 30 --seed 0 \
		--profiles tracker_noise --out out/tracker-table --no-bags
sweep: setup
	$(VENV)/bin/we_sweep --modes we we_numeric --tolerance 0 0.003 0.01 0.03 0.1 --e-bound 0.5 1 2 \
		--episodes 6 --seed 0 --out out/sweep
figures: setup
	$(VENV)/bin/we_figures --out out/figures
# Needs the hand photographs in ../shared/data/hands (or WE_SHARED_DIR); rewrites the committed
# ros2_ws/src/sim_operator/sim_operator/data/tracker_noise.json (the operator model reads it).
tracker-noise: setup
	$(VENV)/bin/we_tracker_noise

bench: setup
	@for f in bench/bench_*.py; do $(PY) $$f || exit 1; done

# The generated parts of docs/: every node's parameter table (docs/parameters.md), from the
# packages' PARAMETERS (tests/test_node_parameters.py fails when it is stale); docs/evaluation.md
# and the README's results table from results/ and docs/templates/ (tests/test_results_docs.py).
docs: setup
	$(PY) -m we_bringup.parameter_docs docs/parameters.md
	$(PY) -m we_evaluation.results_docs

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log out
	rm -rf $(STANDALONE_WS)
