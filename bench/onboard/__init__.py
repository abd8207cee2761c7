"""The onboard benchmark behind ``onboard bench``: ``flights`` flies the simulator with the
in-process agent, ``score`` turns the flights' outcomes into the JSON summary."""
