"""One thin adapter per engine. Only these modules import or start an engine."""
