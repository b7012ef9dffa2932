# PI2, thesis Table 6.1. `noise` is the exploration std; it defaults to the
# value tuned for the task (configs/tuned/pi2_<task>.yaml), as the thesis
# tuned noise per task.
name: pi2
rollouts: 15  # K new rollouts per update (thesis: 15)
reuse: 0  # elite rollouts kept and re-evaluated (6.4.4, 6.7.1)
noise_mode: active_basis  # noise on the most active basis function (6.4)
h: 10.0                 # eq. 6.27
decay: 1.0  # noise annealing sigma * decay^n
noise: 0.1
