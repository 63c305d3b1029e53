# expect: resource
# An expression nested deeper than the static gate allows.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    x = -(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(-(action_sequence.mean()))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))
    return x
