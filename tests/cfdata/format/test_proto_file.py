"""The commented cfdata.proto that ships with the package says exactly what the descriptors
embedded in every recording say."""

import re
from importlib.resources import files

from cfdata.format.schema import proto_text


def test_the_proto_file_matches_the_embedded_descriptors():
    source = (files("cfdata.format") / "cfdata.proto").read_text()
    code = [re.sub(r"\s*//.*$", "", line).rstrip() for line in source.splitlines()]
    assert "\n".join(line for line in code if line.strip()) == proto_text()
