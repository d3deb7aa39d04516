import torch

from cfdata.data.layout import LAYOUT
from cfmodels.tokenizer import Tokenizer, token_index


def test_token_is_robot_then_object_then_goal():
    index = token_index(LAYOUT)
    assert index.shape == (1, LAYOUT.dim)
    robot = LAYOUT.slice("robot.time_left_for_task").start
    goal = LAYOUT.slice("goal_block.type").start
    assert index[0, 0] == robot and index[0, -11] == goal


def test_identity_fast_path_equals_the_general_gather():
    fast = Tokenizer()
    general = Tokenizer()
    general.identity = False
    x = torch.randn(3, 5, LAYOUT.dim)
    assert fast.identity
    assert torch.equal(fast(x), general(x))
    tokens = general(x)
    assert tokens.shape == (3, 5, 1, LAYOUT.dim)
    assert torch.equal(fast.merge(tokens), general.merge(tokens))
    assert torch.equal(general.merge(tokens), x)
