# Mountain car VP (Section 4, Table 1): reaching the goal with |v| > 0.005 pays -100 and ends the episode.
defaults:
  - mountain_car
  - _self_
name: mountain_car_vp
reward_scale: 100.0        # rewards {-100, -1, 0} divided by 100 -> [-1, 0]
physics:
  velocity_penalty: -100.0
