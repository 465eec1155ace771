"""MCAP bags of ROS 2 messages that rosbag2 reads, written and read with ``mcap`` / ``mcap_ros2``, without rosbag2.

The layout is what ``rosbag2_storage_mcap`` (Jazzy) writes: profile ``ros2``; one ``ros2msg`` schema
per type; one ``cdr`` channel per topic with ``offered_qos_profiles`` and ``topic_type_hash``; on
close a ``rosbag2`` metadata record (``BagMetadata`` v9), the summary and footer, optionally
``metadata.yaml`` in the bag folder (``ros2 bag info <folder>`` opens it). One job per module:
:mod:`.msgdefs` type names, schema text, type hashes; :mod:`.metadata` QoS YAML, ``BagMetadata``,
``metadata.yaml``; :mod:`.writer` :class:`BagWriter`; :mod:`.reader` files, decoded messages,
summaries; :mod:`.episodes` trainer bags back into replay episodes; :mod:`.reindex` repair of a
killed writer's bag; :mod:`.cli` ``python -m ctr_policy.bags info|echo PATH``. All import without
rclpy; :meth:`BagWriter.write_message` and :func:`episodes_from_bags` need the sourced ROS environment.
"""

from ctr_policy.bags.cli import format_summary, main
from ctr_policy.bags.episodes import episodes_from_bags, format_skipped
from ctr_policy.bags.errors import BagError
from ctr_policy.bags.metadata import qos_profile_dict, qos_profiles_yaml, rosbag2_metadata
from ctr_policy.bags.msgdefs import interface_file, message_definition, normalize_type_name, type_hash, type_name_of
from ctr_policy.bags.reader import BagMessage, bag_summary, mcap_files, read_messages
from ctr_policy.bags.reindex import reindex_bag
from ctr_policy.bags.writer import BagWriter

__all__ = [
    "BagError", "BagMessage", "BagWriter", "bag_summary", "episodes_from_bags", "format_skipped", "format_summary",
    "interface_file", "main", "mcap_files", "message_definition", "normalize_type_name", "qos_profile_dict",
    "qos_profiles_yaml", "read_messages", "reindex_bag", "rosbag2_metadata", "type_hash", "type_name_of",
]
