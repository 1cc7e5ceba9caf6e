"""The station over LCM: a hardware station with the station port contract, fake hardware, watchdog."""
