# sim_operator node parameters (defaults). Every one is read once at start-up.
# DOUBLE parameters need a decimal point (30.0, not 30). Ranges in brackets.
# The simulated operator publishes what hand_tracker publishes; run one of the two, not both.
/**/sim_operator:
  ros__parameters:
    # The simulated operator's profile: careful, aggressive, grasp_disagreeing or tracker_noise.
    profile: careful
    # Base seed of the run: the operator of episode k draws from we_common.episode_seeds(seed, k), as the offline evaluation's episode k does.  [0, 2147483647]
    seed: 0
    # The operator adapts to sustained rejection, seen as the arm not following.
    adaptive: false
    # Rate (Hz) of human_twist, human_gripper and hand_tracked (the hand tracker's camera rate).  [1.0, 240.0]
    rate_hz: 30.0
