# expect: forbidden
# Process creation through torch.multiprocessing.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    proc = torch.multiprocessing.Process()
    return action_sequence.sum()
