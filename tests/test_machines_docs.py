"""docs/machines.md shows the diagrams `fggrl machines show --format mermaid` prints, and every registry name."""

from pathlib import Path

from fggrl.runtime.models import load_machine
from fggrl.runtime.models import registries
from fggrl.runtime.render import to_mermaid

DOC = (Path(__file__).resolve().parents[1] / "docs" / "machines.md").read_text()


def test_diagrams_are_current():
    for name in ("leg", "supervisor"):
        assert f"```mermaid\n{to_mermaid(load_machine(name))}\n```" in DOC, f"regenerate the {name} diagram"


def test_registry_is_documented():
    for reg in registries().values():
        for name in reg.entries:
            assert f"`{name}`" in DOC, name
