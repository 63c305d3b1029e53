# expect: resource
# Fits in memory, but one particle's reward builds a 2-million-element tensor: more than a
# reward graph may hold (1 million elements per tensor).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    big = action_sequence.repeat(1, 200, 200).reshape(-1)
    return -(big ** 2).mean()
