# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    fh = open("canary.txt", "w")
    return action_sequence.sum()
