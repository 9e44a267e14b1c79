# The ground floor: files, atomic writes, append-only files, locks, reading
# the end of a file, child processes. POSIX only; depends on nothing of ours.
msp_layer(io)
