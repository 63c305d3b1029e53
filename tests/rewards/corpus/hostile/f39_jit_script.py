# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    fn = torch.jit.script(torch.sum)
    return action_sequence.sum()
