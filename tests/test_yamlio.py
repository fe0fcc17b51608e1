import pytest

from factory import yamlio
from factory.errors import InputError


def test_positions_point_at_keys_and_items(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("name: q\nstages:\n  - id: a\n    with: {x: 1, y: [1, 2]}\n  - id: b\n")
    doc = yamlio.load(path, display="p.yaml")
    assert doc.data["stages"][1]["id"] == "b"
    assert doc.where(("stages", 0, "with", "y")) == "p.yaml:4:18"
    assert doc.where(("stages", 1, "id")) == "p.yaml:5:5"
    assert doc.where(("stages", 1, "missing", "deeper")) == "p.yaml:5:5"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: [1, 2\nb: 3\n", "p.yaml:2:2: invalid YAML (expected ',' or ']', but got ':')"),
        ("a:\n  {x: 1}: 2\n", "p.yaml:2:3: invalid YAML (mapping keys must be plain scalars)"),
    ],
)
def test_bad_yaml_is_one_positioned_line(tmp_path, text, message):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        yamlio.load(path, display="p.yaml")
    assert str(err.value) == message


def test_missing_file(tmp_path):
    with pytest.raises(InputError) as err:
        yamlio.load(tmp_path / "none.yaml", display="none.yaml")
    assert str(err.value) == "none.yaml: cannot read (no such file or directory)"
