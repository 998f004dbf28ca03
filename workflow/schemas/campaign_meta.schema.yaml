# Metadata YAML of a measured campaign: refers to the library's single source of truth,
# commaware/channel/schemas/campaign_meta.schema.yaml (see rssi_table.schema.yaml here).
$schema: "https://json-schema.org/draft/2020-12/schema"
$ref: "../../commaware/channel/schemas/campaign_meta.schema.yaml"
