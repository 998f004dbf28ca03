"""commaware — communication-aware robotics (Y. Yan, 2016), as a library.

Subpackages and modules (see DESIGN.md):

- :mod:`commaware.channel` — RSSI ingestion, Lemma 1 fit, Lemma 2 prediction, simulator (ch. 2.1, 3.1)
- :mod:`commaware.comm` — BER and communication power models (ch. 2.2)
- :mod:`commaware.motion` — motion energy models (ch. 2.3)
- :mod:`commaware.claims` — the registry of the dissertation's checkable claims
- :mod:`commaware.report` — the HTML reproduction report builder
"""

__version__ = "0.1.0"
