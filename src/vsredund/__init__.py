"""vsredund: redundancy-based visual servoing with the large projection operator.

Marey & Chaumette, "A new large projection operator for the redundancy framework", ICRA 2010.
The math core (:mod:`vsredund.control`, :mod:`vsredund.vision.features`, :mod:`vsredund.spatial`)
is pure numpy; simulators, renderers and loggers live at the edges and are imported only where used.

    import vsredund
    result = vsredund.run("paper-case2b")
    print(result.status, result.metrics["iterations"])
    result.write("out")                      # metrics.json + trajectory.csv
    again = vsredund.load_result("out")      # the same Result, without running again
"""

from vsredund.api import Result, Status, load, load_result, run
from vsredund.config import Scenario

__version__ = "0.1.0"

__all__ = ["Result", "Scenario", "Status", "__version__", "load", "load_result", "run"]
