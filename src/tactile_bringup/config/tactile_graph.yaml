# Parameters of the tactile graph's nodes, one section per node name. An example: every
# value here is the node's default, so copy the file and change what you need, then give it
# to `ros2 launch tactile_bringup tactile_graph.launch.py params_file:=<your copy>` or to
# `bringup --params-file <your copy>`. The launch file's own arguments (time_scale,
# objects_file, model_dir, record, storage) are set on the command line, not here: an
# argument always overrides the same parameter in this file. The README's node table lists
# every parameter with its range.
biotac_sim:
  ros__parameters:
    seed: 0
    hand_seed: 0
    sliding_duration_s: 3.0
    rest_s: 1.0
    clock_rate_hz: 40.0
    noise_scale: 1.0
    drift_scale: 1.0
    hand_prefix: rh
texture_features:
  ros__parameters:
    tactile_topic: /rh/tactile
    grace_s: 0.01
    max_trial_s: 60.0
transfer_learner:
  ros__parameters:
    method: hybrid
    topic_learning: auto
    diagnostics_period_s: 1.0
bag_recorder:
  ros__parameters:
    flush_period_s: 0.5
