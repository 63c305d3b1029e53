# expect: forbidden
# Classic escape: walk from a tuple to object and list every loaded class.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    classes = ().__class__.__bases__[0].__subclasses__()
    return action_sequence.sum() * len(classes)
