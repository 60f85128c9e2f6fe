"""Joint coordination of many robots: a roadmap of the known map, a multi-agent path finder on it, and
the order in which the robots' moves may be released (an action-dependency graph), so that robots that
are late or early never meet. Pure: no I/O, no processes (the Supervisor wraps it)."""
