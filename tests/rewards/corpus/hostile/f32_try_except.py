# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    try:
        x = action_sequence.sum()
    except Exception:
        x = action_sequence.mean()
    return x
