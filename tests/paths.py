"""Where the tests find the repository's files, wherever the test module sits."""

from pathlib import Path

#: The repository's root (holds models/, ltlsyn/, abstraction/).
REPO = Path(__file__).resolve().parent.parent
#: The corpus of malformed model files, each with the message it must produce.
MALFORMED = sorted((REPO / "tests" / "ltlsyn" / "io" / "malformed").glob("*.toml"))
