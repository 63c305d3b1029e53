# expect: forbidden
# A stage calling another stage (stages must be self-contained).
num_stages = 2

def stage1_guidance(keypoints, action_sequence):
    return -(action_sequence ** 2).mean()

def stage2_guidance(keypoints, action_sequence):
    return stage1_guidance(keypoints, action_sequence)
