# Section 3.4: the NS mountain car is tested for 3000 episodes; Table 2 averages its last 500.
episodes: 3000
last: 500
