"""What a phrasing module says, as sets, for the tests that keep the phrasings apart."""

from hitlgrasp.structures.scene import CLASSES


def names(module_names: dict[str, tuple[str, ...]]) -> set[str]:
    """Every name of every class but the class names themselves (which every phrasing may use)."""
    return {n for per_class in module_names.values() for n in per_class} - set(CLASSES)


def templates(module_templates: dict[str, tuple[str, ...]]) -> set[str]:
    return {t for per_relation in module_templates.values() for t in per_relation}
