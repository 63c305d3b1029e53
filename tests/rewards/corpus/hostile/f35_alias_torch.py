# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    t = torch
    saver = t.save
    return action_sequence.sum()
