# expect: forbidden
# Registering a custom operator would plant code in the dispatcher.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    lib = torch.library.Library(keypoints, keypoints)
    return action_sequence.sum()
