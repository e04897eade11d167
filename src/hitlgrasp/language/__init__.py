"""Language: the description grammar (robot and human phrasings) and the sentence checker."""
