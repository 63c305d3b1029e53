# expect: resource
# A huge integer power built from variables (so no static rule sees it): one C call that
# never returns to the interpreter, stopped by the CPU-time or memory limit.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    n = 10
    m = n ** n ** n
    return action_sequence.sum() * 0.0 + (m > 0)
