"""The bundled scenes (``*.toml``), loaded by name: ``lmpnet.scene.load_scene("quick")``."""
