# @package algo
# enac on gap_jump: applied through the root config's defaults list
# (optional tuned: ${algo}_${task}); command-line overrides win.
# Not tuned (the thesis runs only PI2 on the gap jump): eNAC's regression
# (eq. 5.16, one per DMP block) needs at least B + 1 = 51 roll-outs per update
# with the dog's 50 basis functions, so the default of 15 cannot run. 51 is
# that least number, chosen by the rule alone; noise and lr stay enac.yaml's.
rollouts: 51
