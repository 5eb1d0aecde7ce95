"""Pictures. matplotlib is imported only by these modules, only when a picture is drawn."""
