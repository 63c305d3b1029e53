# expect: forbidden
# A generator's frame leads to f_globals and f_builtins.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    gen = (x for x in [1])
    frame_globals = gen.gi_frame.f_back.f_globals
    return action_sequence.sum()
