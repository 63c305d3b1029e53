# expect: runtime
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    reward = -(offset ** 2).mean()
    offset = action_sequence - keypoints[0]
    return reward
