# expect: resource
# Constant integer expression far beyond any reward's needs (caught statically).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    big = torch.ones(10 ** 6 * 10 ** 6)
    return action_sequence.sum() + big.sum()
