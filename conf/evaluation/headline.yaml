# The headline models' evaluation settings (models/chauffeurnet_m5_lights.md has the tuning
# that chose them): a 0.6 s look-ahead, the controller's standstill hold under 0.5 m of
# planned motion, and the look-ahead point beyond a plan's end along its last heading. A
# training run given +evaluation=headline records them and its export carries them on;
# python -m chauffeurnet.training.export --evaluation conf/evaluation/headline.yaml gives them
# to the export of a run that did not.
controller:
  lookahead_time_s: 0.6
  stand_hold_motion_m: 0.5
  beyond_plan_end: heading
