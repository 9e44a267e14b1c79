# The ground floor: files, atomic writes, append-only files, locks, reading
# the end of a file, child processes, zstd-framed files. POSIX and libzstd;
# depends on nothing of ours.
msp_layer(io zstd::libzstd_shared)
