from factory.hands import load_hand
from factory.sim import sim_hand


def test_sim_hand_reads_the_pack():
    pack = load_hand("leap")
    hand = sim_hand(pack)
    assert hand.root_body == pack.spec.root_body == "palm"
    assert hand.joint_names == tuple(pack.joint_names) and len(hand.joint_names) == 16
    assert [f.name for f in hand.fingers] == ["index", "middle", "ring", "thumb"]
    assert hand.thumb == "thumb" and hand.fingers[3].tip_body == "th_ds"
    assert hand.kp == {"dexgraspbench": 5.0, "factory": 5.0}
    assert hand.pack is pack
