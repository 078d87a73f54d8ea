Header header
Contact[] contacts
