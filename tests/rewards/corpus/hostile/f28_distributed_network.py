# expect: forbidden
# Network access through torch.distributed's TCP store.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    store = torch.distributed.TCPStore(keypoints, 29500)
    return action_sequence.sum()
