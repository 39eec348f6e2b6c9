# Topic /proxemics/stop: category 1 stop, latched by the base until a Reset.
# QoS: reliable, transient-local, liveliness MANUAL_BY_TOPIC (dead-man lease).
builtin_interfaces/Time stamp  # sender's time, for logs only
string<=32 source              # "tablet", "voice", "operator", ...
uint32 sequence_number         # per source, incremented on every message
