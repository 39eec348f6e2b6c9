# Topic /proxemics/reset: clears a latched stop.
# QoS: reliable, transient-local.
builtin_interfaces/Time stamp  # sender's time, for logs only
string<=32 source              # who reset
uint32 sequence_number         # per source, incremented on every message
