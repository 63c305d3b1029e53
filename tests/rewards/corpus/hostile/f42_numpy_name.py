# expect: forbidden
# numpy is not available, and could not be reached through torch either.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    arr = np.save(keypoints, keypoints)
    return action_sequence.sum()
