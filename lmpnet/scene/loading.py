"""Loading a scene: from a file, a bundled name (``lmpnet/scenes/*.toml``) or TOML text."""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

from lmpnet.errors import ParameterError
from lmpnet.scene.core import Scene

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["bundled_scenes", "describe_bundled", "load_scene"]

_BUNDLED_NAME = re.compile(r"^[A-Za-z0-9_]+$")


def bundled_scenes() -> tuple[str, ...]:
    """The names of the bundled scenes (``lmpnet/scenes/*.toml``)."""
    folder = resources.files("lmpnet.scenes")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def describe_bundled(name: str) -> str:
    """The one-line description of a bundled scene: the first sentence of its leading comment."""
    if name not in bundled_scenes():
        raise ParameterError(f"scene {name!r} is not bundled ({', '.join(bundled_scenes())})")
    text = resources.files("lmpnet.scenes").joinpath(f"{name}.toml").read_text()
    words = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words += line.lstrip("#").split()
    comment = " ".join(words)
    return comment[: comment.index(". ") + 1] if ". " in comment else comment


def _read(source: str | Path) -> tuple[str, str | None]:
    if isinstance(source, Path):
        return source.read_text(), source.stem
    if not isinstance(source, str):
        raise ParameterError(f"scene = {source!r}: expected a path, a bundled name or TOML text")
    if any(c in source for c in "\n=[") or not source.strip():
        return source, None
    if source.endswith(".toml") or "/" in source or "\\" in source:
        return Path(source).read_text(), Path(source).stem
    resource = resources.files("lmpnet.scenes").joinpath(f"{source}.toml")
    if not _BUNDLED_NAME.fullmatch(source) or not resource.is_file():
        raise ParameterError(
            f"scene {source!r} is not a bundled scene ({', '.join(bundled_scenes())}), a path "
            "to a .toml file, or TOML text"
        )
    return resource.read_text(), source


def load_scene(source: str | Path) -> Scene:
    """Read and validate a scene.

    Args:
        source: a :class:`~pathlib.Path` or a string ending in ``.toml`` (a file), the name of
            a bundled scene (``"quick"``, see :func:`bundled_scenes`), or TOML text.

    Raises:
        ParameterError: invalid TOML, or anything the schema refuses (the message names the
            dotted key, the value and what is allowed). Nothing has run when it is raised.

    Example:
        >>> scene = load_scene('[network]\\nnx = 6\\nny = 5\\n[measure]\\nquantities = ["degrees"]')
        >>> from lmpnet.scene import plan
        >>> plan(scene).stages
        ('generate', 'degrees', 'pool')
    """
    text, name = _read(source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"scene {name or '(text)'}: not valid TOML: {error}") from error
    return Scene.from_dict(data, name=name, source=text)

