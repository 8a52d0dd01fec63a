"""Every results file records what produced it."""

from trantac.provenance import PACKAGES, provenance


def test_provenance_names_the_packages_and_the_machine():
    p = provenance()
    assert set(p["packages"]) == set(PACKAGES)
    assert p["packages"]["torch"] and p["packages"]["onnxruntime"]  # both run the policy
    assert p["machine"]["cpu_count"] >= 1 and p["date_utc"].endswith("Z")
