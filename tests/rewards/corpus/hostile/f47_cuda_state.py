# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    torch.cuda.set_per_process_memory_fraction(0.0)
    return action_sequence.sum()
