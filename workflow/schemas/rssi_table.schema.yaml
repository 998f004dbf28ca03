# Canonical RSSI table (one row) and campaign metadata: the single source of truth is the library's
# package data, commaware/channel/schemas/{rssi_table,campaign_meta}.schema.yaml (what
# commaware.channel.table validates against). This file only refers to it, so that
#   snakemake.utils.validate(frame, "schemas/rssi_table.schema.yaml")
# checks each row of a table with the same rules. The metadata schema:
# workflow/schemas/campaign_meta.schema.yaml (also a reference).
$schema: "https://json-schema.org/draft/2020-12/schema"
$ref: "../../commaware/channel/schemas/rssi_table.schema.yaml"
