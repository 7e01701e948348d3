"""The on-disk dataset, read and written, with no physics and no Ray: the shard format, the writer,
the strict records reader, the manifest, Dataset, the training stream and verify."""
