# expect: syntax
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    print "reward"
    return -action_sequence.mean()
