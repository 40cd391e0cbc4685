"""The campaigns shipped inside the package (``brakelab/campaigns/*.yaml``), runnable by bare
name from any directory: ``brakelab run quick``, ``brakelab campaign list``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from brakelab.errors import BrakelabInputError, did_you_mean

BUNDLED_DIR = Path(__file__).resolve().parent.parent / "campaigns"


@dataclass(frozen=True)
class BundledCampaign:
    name: str  # the bare name: the file name without .yaml
    path: Path
    description: str  # first sentence of the campaign's description


def bundled_campaign_paths() -> dict[str, Path]:
    """Bare name -> file of every bundled campaign, sorted by name."""
    return {p.stem: p for p in sorted(BUNDLED_DIR.glob("*.yaml"))}


def bundled_campaigns() -> list[BundledCampaign]:
    """The bundled campaigns with a one-line description each."""
    out = []
    for name, path in bundled_campaign_paths().items():
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        except (OSError, yaml.YAMLError):
            data = {}
        text = " ".join(str(data.get("description", "")).split())
        first = text.split(". ")[0].rstrip(".")
        out.append(BundledCampaign(name, path, first + ("." if first else "")))
    return out


def resolve_campaign(ref: str | Path) -> Path:
    """A campaign file: ``ref`` itself when it is a path that exists, else the bundled campaign
    of that bare name (``quick`` or ``quick.yaml``). A clear error, with the bundled names and a
    suggestion, when neither exists."""
    path = Path(ref)
    if path.exists():
        return path
    names = bundled_campaign_paths()
    stem = path.name.removesuffix(".yaml").removesuffix(".yml")
    if path.parent == Path(".") and stem in names:
        return names[stem]
    raise BrakelabInputError(
        "no such campaign file, and no bundled campaign of that name",
        file=str(ref),
        expected="a campaign YAML file, or a bundled campaign: " + ", ".join(names),
        suggestion=did_you_mean(stem, list(names)),
    )
